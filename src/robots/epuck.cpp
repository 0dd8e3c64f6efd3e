#include "entrap/robots/epuck.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <cctype>
#include <charconv>
#include <filesystem>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "entrap/run_folder.hpp"
#include "internal/param_front.hpp"
#include "internal/format.hpp"

namespace entrap {

namespace {

void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xff);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
std::uint16_t get16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }

// Byte offsets in the sensor payload.
constexpr std::size_t off_accelerometer = 0, off_proximity = 37, off_tof = 69, off_steps = 79, off_battery = 83;

}  // namespace

std::array<std::uint8_t, epuck_command_size> encode_command(const EpuckCommand& c) {
  std::array<std::uint8_t, epuck_command_size> b{};
  b[0] = epuck_command_id;
  b[1] = static_cast<std::uint8_t>((c.request_image ? 1 : 0) | (c.request_sensors ? 2 : 0));
  b[2] = c.settings;
  put16(&b[3], static_cast<std::uint16_t>(c.left));
  put16(&b[5], static_cast<std::uint16_t>(c.right));
  b[7] = c.leds;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j) b[8 + 3 * k + j] = c.rgb[k][j];
  b[20] = c.sound;
  return b;
}

std::optional<EpuckCommand> decode_command(std::span<const std::uint8_t> b) {
  if (b.size() != epuck_command_size || b[0] != epuck_command_id) return std::nullopt;
  EpuckCommand c;
  c.request_image = b[1] & 1;
  c.request_sensors = b[1] & 2;
  c.settings = b[2];
  c.left = static_cast<std::int16_t>(get16(&b[3]));
  c.right = static_cast<std::int16_t>(get16(&b[5]));
  c.leds = b[7];
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j) c.rgb[k][j] = b[8 + 3 * k + j];
  c.sound = b[20];
  return c;
}

std::array<std::uint8_t, epuck_sensor_size> encode_sensors(const EpuckSensors& s) {
  std::array<std::uint8_t, epuck_sensor_size> b{};
  for (int k = 0; k < 3; ++k) put16(&b[off_accelerometer + 2 * k], static_cast<std::uint16_t>(s.accelerometer[k]));
  for (int k = 0; k < 8; ++k) put16(&b[off_proximity + 2 * k], s.proximity[k]);
  put16(&b[off_tof], s.tof_mm);
  put16(&b[off_steps], static_cast<std::uint16_t>(s.left_steps));
  put16(&b[off_steps + 2], static_cast<std::uint16_t>(s.right_steps));
  put16(&b[off_battery], s.battery_raw);
  return b;
}

std::optional<EpuckSensors> decode_sensors(std::span<const std::uint8_t> b) {
  if (b.size() != epuck_sensor_size) return std::nullopt;
  EpuckSensors s;
  for (int k = 0; k < 3; ++k) s.accelerometer[k] = static_cast<std::int16_t>(get16(&b[off_accelerometer + 2 * k]));
  for (int k = 0; k < 8; ++k) s.proximity[k] = get16(&b[off_proximity + 2 * k]);
  s.tof_mm = get16(&b[off_tof]);
  s.left_steps = static_cast<std::int16_t>(get16(&b[off_steps]));
  s.right_steps = static_cast<std::int16_t>(get16(&b[off_steps + 2]));
  s.battery_raw = get16(&b[off_battery]);
  return s;
}

Reply parse_reply(std::span<const std::uint8_t> buffer) {
  Reply r;
  if (buffer.empty()) return r;
  r.header = buffer[0];
  switch (buffer[0]) {
    case epuck_reply_empty:
      r.status = ReplyStatus::empty;
      r.consumed = 1;
      return r;
    case epuck_reply_sensors:
      if (buffer.size() < 1 + epuck_sensor_size) return r;
      r.status = ReplyStatus::sensors;
      r.consumed = 1 + epuck_sensor_size;
      r.sensors = decode_sensors(buffer.subspan(1, epuck_sensor_size));
      return r;
    case epuck_reply_image:
      if (buffer.size() < 1 + epuck_image_size) return r;
      r.status = ReplyStatus::image;
      r.consumed = 1 + epuck_image_size;
      return r;
    default:
      r.status = ReplyStatus::malformed;
      return r;
  }
}

// ---- Pose datagrams --------------------------------------------------------

namespace {

// Splits on spaces and tabs.
std::vector<std::string_view> fields_of(std::string_view line) {
  std::vector<std::string_view> out;
  size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
    const size_t start = k;
    while (k < line.size() && line[k] != ' ' && line[k] != '\t') ++k;
    if (k > start) out.push_back(line.substr(start, k - start));
  }
  return out;
}

bool read_double(std::string_view f, double& v) {
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
  return ec == std::errc() && end == f.data() + f.size() && std::isfinite(v);
}

}  // namespace

PoseParse parse_pose_datagram(std::string_view text) {
  PoseParse out;
  if (text.size() > max_pose_datagram) {
    out.error = "datagram of " + std::to_string(text.size()) + " bytes is over the limit of " + std::to_string(max_pose_datagram);
    return out;
  }
  int line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    for (const char c : line)
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t') {
        out.error = "line " + std::to_string(line_no) + ": control byte " +
                    std::to_string(static_cast<int>(static_cast<unsigned char>(c))) +
                    " (a pose line is ASCII text: marker x y heading time)";
        out.poses.clear();
        return out;
      }
    const auto f = fields_of(line);
    if (f.empty() || f[0][0] == '#') continue;
    auto fail = [&](const std::string& what) {
      out.error = "line " + std::to_string(line_no) + ": " + what + " (expected: marker x y heading time)";
      out.poses.clear();
      return out;
    };
    if (f.size() != 5) return fail(std::to_string(f.size()) + " fields");
    PoseRecord p;
    const auto [end, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), p.marker);
    if (ec != std::errc() || end != f[0].data() + f[0].size() || p.marker < 0)
      return fail("marker '" + std::string(f[0]) + "' is not a non-negative integer");
    const char* names[] = {"x", "y", "heading", "time"};
    double* into[] = {&p.position.x, &p.position.y, &p.heading, &p.time};
    for (int k = 0; k < 4; ++k)
      if (!read_double(f[k + 1], *into[k])) return fail(std::string(names[k]) + " '" + std::string(f[k + 1]) + "' is not a finite number");
    out.poses.push_back(p);
  }
  return out;
}

std::string format_pose_line(const PoseRecord& p) {
  std::string s = std::to_string(p.marker);
  for (const double v : {p.position.x, p.position.y, p.heading, p.time}) {
    s += ' ';
    append_number(s, v);
  }
  s += '\n';
  return s;
}

// ---- The robots file -------------------------------------------------------

RobotsFile parse_robots_file(const std::string& text, const std::string& file) {
  YAML::Node root = parse_yaml(text, file);
  auto source = std::make_shared<SourceInfo>();
  source->file = file;
  Json resolved;
  ParamReader top = yaml_reader(root, "", source, &resolved);
  RobotsFile out;
  if (!top.has("robots")) top.fail("robots", "is required: a list of {id, address, marker}, one per robot");
  std::set<std::string> ids;
  std::set<std::int64_t> markers;
  for (ParamReader& r : top.children("robots")) {
    RobotSpec spec;
    spec.id = r.text("id", std::to_string(out.robots.size()));
    if (spec.id.empty()) r.fail("id", "must not be empty");
    if (!ids.insert(spec.id).second) r.fail("id", "'" + spec.id + "' names two robots (ids must be unique)");
    if (!r.has("address"))
      r.fail("address", "is required: the robot's IPv4 address or host name, optionally host:port (port 1000 by default)");
    std::string address = r.text("address", "");
    const size_t colon = address.rfind(':');
    if (colon != std::string::npos) {
      const std::string port = address.substr(colon + 1);
      unsigned value = 0;
      const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
      if (ec != std::errc() || end != port.data() + port.size() || value == 0 || value > 65535)
        r.fail("address", "port '" + port + "' is not a number from 1 to 65535");
      spec.port = static_cast<std::uint16_t>(value);
      address.resize(colon);
    }
    if (address.empty()) r.fail("address", "has no host");
    if (const std::string why = host_problem(address); !why.empty()) r.fail("address", why);
    spec.host = address;
    if (!r.has("marker")) r.fail("marker", "is required: the id of this robot's body in the pose stream");
    spec.marker = r.integer("marker", 0, 0, std::numeric_limits<std::int64_t>::max());
    if (!markers.insert(spec.marker).second) r.fail("marker", std::to_string(spec.marker) + " is used twice (markers must be unique)");
    r.finish();
    out.robots.push_back(spec);
  }
  if (out.robots.empty()) top.fail("robots", "lists no robot");
  for (ParamReader& t : top.children("targets")) {
    if (!t.has("marker")) t.fail("marker", "is required: the id of this target's body in the pose stream");
    const std::int64_t m = t.integer("marker", 0, 0, std::numeric_limits<std::int64_t>::max());
    if (!markers.insert(m).second) t.fail("marker", std::to_string(m) + " is used twice (markers must be unique)");
    t.finish();
    out.target_markers.push_back(m);
  }
  if (out.target_markers.empty()) top.fail("targets", "is required: a list of {marker}, one per target");
  {
    ParamReader m = top.child("mocap");
    out.mocap_bind = m.text("bind", out.mocap_bind);
    out.mocap_port = static_cast<std::uint16_t>(m.integer("port", out.mocap_port, 1, 65535));
    m.finish();
  }
  {
    ParamReader s = top.child("safety");
    BridgeSafety& b = out.safety;
    b.pose_timeout = s.number("pose_timeout", b.pose_timeout, Range::positive());
    b.reply_timeout = s.number("reply_timeout", b.reply_timeout, Range::positive());
    b.startup_timeout = s.number("startup_timeout", b.startup_timeout, Range::positive());
    b.reconnect_interval = s.number("reconnect_interval", b.reconnect_interval, Range::positive());
    s.finish();
  }
  top.finish();
  return out;
}

RobotsFile load_robots_file(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw ScenarioError(path, 0, 0, "", "is a folder, not a robots file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path, 0, 0, "", "cannot open the robots file");
  std::ostringstream ss;
  ss << in.rdbuf();
  RobotsFile f = parse_robots_file(ss.str(), path);
  f.source = path;
  return f;
}

std::string host_problem(const std::string& host) {
  // Dotted numbers are an IPv4 literal, and must be a valid one.
  if (host.find_first_not_of("0123456789.") == std::string::npos) {
    in_addr a{};
    if (inet_pton(AF_INET, host.c_str(), &a) != 1) return "'" + host + "' is not an IPv4 address (four numbers from 0 to 255, as 192.168.1.20)";
    return {};
  }
  const std::string why = "'" + host + "' is neither an IPv4 address nor a host name (ASCII letters, digits, '-' and '.', labels of 1 to 63)";
  if (host.size() > 253) return why;
  size_t label = 0;
  for (size_t i = 0; i <= host.size(); ++i) {
    const char c = i < host.size() ? host[i] : '.';
    if (c == '.') {
      if (label == 0 || label > 63 || host[i - 1] == '-' || host[i - label] == '-') return why;
      label = 0;
    } else if (std::isalnum(static_cast<unsigned char>(c)) && static_cast<unsigned char>(c) < 128) {
      ++label;
    } else if (c == '-') {
      ++label;
    } else {
      return why;
    }
  }
  return {};
}

}  // namespace entrap
