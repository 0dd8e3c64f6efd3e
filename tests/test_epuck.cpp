#include "entrap/robots/epuck.hpp"

#include <gtest/gtest.h>

#include "helpers.hpp"

#include <cmath>
#include <limits>

using namespace entrap;

namespace {
using test::contains;
std::string error_of(const std::string& text) {
  return test::scenario_error([&] { parse_robots_file(text, "robots.yaml"); }, "");
}
const std::string two_robots =
    "robots:\n  - {id: a, address: 10.0.0.5, marker: 1}\n  - {id: b, address: \"10.0.0.6:1001\", marker: 2}\n"
    "targets:\n  - {marker: 7}\n";
}  // namespace

TEST(EpuckCommand, HandComputedBytes) {
  EpuckCommand c;
  c.left = 300;    // 0x012c
  c.right = -300;  // 0xfed4 in two's complement
  const auto b = encode_command(c);
  const std::array<std::uint8_t, 21> want{0x80, 0x02, 0x00, 0x2c, 0x01, 0xd4, 0xfe, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(b, want);
}

TEST(EpuckCommand, EveryField) {
  EpuckCommand c;
  c.request_image = true;
  c.request_sensors = false;
  c.settings = 0x04;
  c.left = -1;     // 0xffff
  c.right = 1000;  // 0x03e8
  c.leds = 0x21;   // LED1 and the front LED
  c.rgb[0] = {100, 0, 50};
  c.rgb[3] = {1, 2, 3};
  c.sound = 0x20;
  const auto b = encode_command(c);
  const std::array<std::uint8_t, 21> want{0x80, 0x01, 0x04, 0xff, 0xff, 0xe8, 0x03, 0x21, 100, 0, 50, 0, 0, 0, 0, 0, 0, 1, 2, 3, 0x20};
  EXPECT_EQ(b, want);
  EXPECT_EQ(decode_command(b), c);
}

TEST(EpuckCommand, DecodeRejectsWrongPackets) {
  auto b = encode_command({});
  EXPECT_FALSE(decode_command(std::span<const std::uint8_t>(b.data(), 20)));
  b[0] = 0x81;
  EXPECT_FALSE(decode_command(b));
}

TEST(EpuckSensors, HandComputedOffsets) {
  EpuckSensors s;
  s.accelerometer = {-2, 0, 0x0102};
  s.proximity[7] = 4095;  // 0x0fff
  s.tof_mm = 0x1234;
  s.left_steps = -2;  // 0xfffe
  s.right_steps = 0x0506;
  s.battery_raw = 3700;  // 0x0e74
  const auto b = encode_sensors(s);
  EXPECT_EQ(b.size(), 104u);
  EXPECT_EQ(b[0], 0xfe);
  EXPECT_EQ(b[1], 0xff);
  EXPECT_EQ(b[4], 0x02);
  EXPECT_EQ(b[5], 0x01);
  EXPECT_EQ(b[51], 0xff);
  EXPECT_EQ(b[52], 0x0f);
  EXPECT_EQ(b[69], 0x34);
  EXPECT_EQ(b[70], 0x12);
  EXPECT_EQ(b[79], 0xfe);
  EXPECT_EQ(b[80], 0xff);
  EXPECT_EQ(b[81], 0x06);
  EXPECT_EQ(b[82], 0x05);
  EXPECT_EQ(b[83], 0x74);
  EXPECT_EQ(b[84], 0x0e);
  EXPECT_EQ(decode_sensors(b), s);
  EXPECT_FALSE(decode_sensors(std::span<const std::uint8_t>(b.data(), 103)));
}

TEST(EpuckReply, StreamParsing) {
  std::vector<std::uint8_t> stream{epuck_reply_sensors};
  const auto payload = encode_sensors({.tof_mm = 99});
  stream.insert(stream.end(), payload.begin(), payload.begin() + 50);
  // Half a sensor packet: wait for the rest.
  EXPECT_EQ(parse_reply(stream).status, ReplyStatus::incomplete);
  stream.insert(stream.end(), payload.begin() + 50, payload.end());
  stream.push_back(epuck_reply_empty);
  const Reply a = parse_reply(stream);
  ASSERT_EQ(a.status, ReplyStatus::sensors);
  EXPECT_EQ(a.consumed, 105u);
  EXPECT_EQ(a.sensors->tof_mm, 99);
  const Reply b = parse_reply(std::span<const std::uint8_t>(stream).subspan(a.consumed));
  EXPECT_EQ(b.status, ReplyStatus::empty);
  EXPECT_EQ(b.consumed, 1u);
  const std::vector<std::uint8_t> junk{0x7f, 0x02};
  const Reply c = parse_reply(junk);
  EXPECT_EQ(c.status, ReplyStatus::malformed);
  EXPECT_EQ(c.header, 0x7f);
  EXPECT_EQ(parse_reply({}).status, ReplyStatus::incomplete);
  const std::vector<std::uint8_t> image_start{epuck_reply_image, 1, 2, 3};
  EXPECT_EQ(parse_reply(image_start).status, ReplyStatus::incomplete);
}

TEST(PoseDatagram, GoodLines) {
  const PoseParse p = parse_pose_datagram("# frame 12\n1 0.5 1.25 -0.5 12.5\r\n\n2\t2\t3\t3.14\t12.5\n");
  ASSERT_EQ(p.error, "");
  ASSERT_EQ(p.poses.size(), 2u);
  EXPECT_EQ(p.poses[0], (PoseRecord{1, {0.5, 1.25}, -0.5, 12.5}));
  EXPECT_EQ(p.poses[1], (PoseRecord{2, {2, 3}, 3.14, 12.5}));
  // A line formatted and parsed back gives the same doubles.
  const PoseRecord r{42, {0.1 + 0.2, 1.0 / 3.0}, -2.0 / 7.0, 1e9 + 0.125};
  const PoseParse q = parse_pose_datagram(format_pose_line(r));
  ASSERT_EQ(q.poses.size(), 1u);
  EXPECT_EQ(q.poses[0], r);
}

TEST(PoseDatagram, BadDatagramsAreRejectedWhole) {
  auto err = [](const std::string& s) {
    const PoseParse p = parse_pose_datagram(s);
    EXPECT_TRUE(p.poses.empty()) << s;
    return p.error;
  };
  EXPECT_TRUE(contains(err("1 0.5 0.5 0 1\n2 0.5 0.5\n"), "line 2: 3 fields (expected: marker x y heading time)"));
  EXPECT_TRUE(contains(err("x 0.5 0.5 0 1\n"), "marker 'x' is not a non-negative integer"));
  EXPECT_TRUE(contains(err("-1 0.5 0.5 0 1\n"), "marker '-1'"));
  EXPECT_TRUE(contains(err("1 0.5 nan 0 1\n"), "y 'nan' is not a finite number"));
  EXPECT_TRUE(contains(err("1 0.5 0.5 1e999 1\n"), "heading '1e999'"));
  EXPECT_TRUE(contains(err("1 0.5 0.5 0 1s\n"), "time '1s'"));
  EXPECT_TRUE(contains(err(std::string("1 0.5\x00 0.5 0 1\n", 14)), "control byte 0"));
  EXPECT_TRUE(contains(err(std::string(70000, ' ')), "over the limit"));
}

TEST(RobotsFile, Good) {
  const RobotsFile f = parse_robots_file(two_robots + "mocap: {port: 6000}\nsafety: {pose_timeout: 0.3}\n", "robots.yaml");
  ASSERT_EQ(f.robots.size(), 2u);
  EXPECT_EQ(f.robots[0].host, "10.0.0.5");
  EXPECT_EQ(f.robots[0].port, 1000);
  EXPECT_EQ(f.robots[1].port, 1001);
  EXPECT_EQ(f.robots[1].marker, 2);
  EXPECT_EQ(f.target_markers, std::vector<std::int64_t>{7});
  EXPECT_EQ(f.mocap_port, 6000);
  EXPECT_DOUBLE_EQ(f.safety.pose_timeout, 0.3);
  EXPECT_DOUBLE_EQ(f.safety.reply_timeout, 1.0);
}

TEST(RobotsFile, EveryBadInput) {
  EXPECT_TRUE(contains(error_of("targets: [{marker: 1}]\n"), "robots: is required"));
  EXPECT_TRUE(contains(error_of("robots: []\ntargets: [{marker: 1}]\n"), "robots: lists no robot"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: h, marker: 1}, {id: a, address: h, marker: 2}]\ntargets: [{marker: 3}]\n"),
                       "robots[1].id: 'a' names two robots"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: h, marker: 1}, {id: b, address: h, marker: 1}]\ntargets: [{marker: 3}]\n"),
                       "robots[1].marker: 1 is used twice"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, marker: 1}]\ntargets: [{marker: 3}]\n"), "robots[0].address: is required"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \"h:0\", marker: 1}]\ntargets: [{marker: 3}]\n"),
                       "port '0' is not a number from 1 to 65535"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \"h:http\", marker: 1}]\ntargets: [{marker: 3}]\n"), "port 'http'"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \":1000\", marker: 1}]\ntargets: [{marker: 3}]\n"), "has no host"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: h}]\ntargets: [{marker: 3}]\n"), "robots[0].marker: is required"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: h, marker: -1}]\ntargets: [{marker: 3}]\n"), "robots[0].marker:"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: h, marker: 1}]\n"), "targets: is required"));
  EXPECT_TRUE(
      contains(error_of("robots: [{id: a, address: h, marker: 1}]\ntargets: [{marker: 1}]\n"), "targets[0].marker: 1 is used twice"));
  EXPECT_TRUE(contains(error_of(two_robots + "safety: {pose_timeout: 0}\n"), "safety.pose_timeout:"));
  EXPECT_TRUE(contains(error_of(two_robots + "safety: {pose_timout: 1}\n"), "did you mean 'pose_timeout'?"));
  EXPECT_TRUE(contains(error_of(two_robots + "mocap: {port: 70000}\n"), "mocap.port:"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, adress: h, marker: 1}]\ntargets: [{marker: 3}]\n"), "robots[0].address: is required"));
  EXPECT_TRUE(contains(error_of("robots: {id: a\n"), "robots.yaml:2:1: YAML syntax error"));
  // Addresses that cannot be one (issue 38): refused when read, not 5 s later.
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: 999.1.1.1, marker: 1}]\ntargets: [{marker: 3}]\n"),
                       "robots[0].address: '999.1.1.1' is not an IPv4 address"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \"10.0.0\", marker: 1}]\ntargets: [{marker: 3}]\n"), "is not an IPv4 address"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \"r\u00f6bot.local\", marker: 1}]\ntargets: [{marker: 3}]\n"),
                       "is neither an IPv4 address nor a host name"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \"-bad.local:1000\", marker: 1}]\ntargets: [{marker: 3}]\n"),
                       "is neither an IPv4 address nor a host name"));
  EXPECT_TRUE(contains(error_of("robots: [{id: a, address: \"a..b\", marker: 1}]\ntargets: [{marker: 3}]\n"), "nor a host name"));
}

TEST(RobotsFile, HostsThatAreAddressesOrNames) {
  EXPECT_EQ(host_problem("192.168.1.20"), "");
  EXPECT_EQ(host_problem("127.0.0.1"), "");
  EXPECT_EQ(host_problem("localhost"), "");
  EXPECT_EQ(host_problem("epuck-3.lab.example"), "");
  EXPECT_NE(host_problem("256.0.0.1"), "");
  EXPECT_NE(host_problem("1.2.3"), "");
  EXPECT_NE(host_problem("host_name"), "");
  EXPECT_NE(host_problem("ho st"), "");
  EXPECT_NE(host_problem(std::string(64, 'a')), "");
  EXPECT_EQ(host_problem(std::string(63, 'a')), "");
}
