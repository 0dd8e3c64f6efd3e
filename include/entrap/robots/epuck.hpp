// Wire formats of `entrap robots` (docs/guides/robots.md): the E-puck2 Wi-Fi
// protocol (TCP port 1000), entrap's motion-capture pose datagrams (UDP),
// and the robots file. Pure encoding and decoding: no sockets here.
#pragma once

#include "entrap/export.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "entrap/params.hpp"
#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// ---- E-puck2 Wi-Fi protocol ----------------------------------------------

constexpr std::size_t epuck_command_size = 21;           // bytes, PC -> robot
constexpr std::size_t epuck_sensor_size = 104;           // bytes after the 0x02 header, robot -> PC
constexpr std::size_t epuck_image_size = 160 * 120 * 2;  // bytes after the 0x01 header (RGB565)
constexpr std::uint8_t epuck_command_id = 0x80;
constexpr std::uint8_t epuck_reply_image = 0x01;
constexpr std::uint8_t epuck_reply_sensors = 0x02;
constexpr std::uint8_t epuck_reply_empty = 0x03;
constexpr std::uint16_t epuck_default_port = 1000;

// The 21-byte command: 0x80, request flags, settings, left and right motor
// speed (steps/s, little-endian int16), LED1/3/5/7 + body + front LED bits,
// the RGB LEDs 2, 4, 6 and 8 (red, green, blue, 0-100 each), sound.
struct EpuckCommand {
  bool request_image = false;                        // request byte bit 0
  bool request_sensors = true;                       // request byte bit 1
  std::uint8_t settings = 0;                         // bit 0 calibrate IR, bit 1 obstacle avoidance, bit 2 motor steps instead of speed
  std::int16_t left = 0;                             // steps/s
  std::int16_t right = 0;                            // steps/s
  std::uint8_t leds = 0;                             // bits: LED1, LED3, LED5, LED7, body, front
  std::array<std::array<std::uint8_t, 3>, 4> rgb{};  // LED2, LED4, LED6, LED8
  std::uint8_t sound = 0;                            // 0 none; 0x20 stops a sound

  bool operator==(const EpuckCommand&) const = default;
};

std::array<std::uint8_t, epuck_command_size> encode_command(const EpuckCommand& c);
// nullopt unless `bytes` is exactly 21 bytes starting with 0x80.
std::optional<EpuckCommand> decode_command(std::span<const std::uint8_t> bytes);

// The fields of the 104-byte sensor packet that entrap reads (offsets in
// docs/guides/robots.md); the rest is kept raw in the log.
struct EpuckSensors {
  std::array<std::int16_t, 3> accelerometer{};  // bytes 0-5, raw
  std::array<std::uint16_t, 8> proximity{};     // bytes 37-52, raw IR proximity
  std::uint16_t tof_mm = 0;                     // bytes 69-70, time-of-flight distance in mm
  std::int16_t left_steps = 0;                  // bytes 79-80, left motor step counter
  std::int16_t right_steps = 0;                 // bytes 81-82
  std::uint16_t battery_raw = 0;                // bytes 83-84, battery ADC value

  bool operator==(const EpuckSensors&) const = default;
};

// The sensor payload (the 104 bytes after the header) for `s`; other bytes zero.
std::array<std::uint8_t, epuck_sensor_size> encode_sensors(const EpuckSensors& s);
// nullopt unless `payload` is exactly 104 bytes.
std::optional<EpuckSensors> decode_sensors(std::span<const std::uint8_t> payload);

// What a robot's reply stream holds next.
enum class ReplyStatus { incomplete, sensors, empty, image, malformed };

struct Reply {
  ReplyStatus status = ReplyStatus::incomplete;
  std::size_t consumed = 0;  // bytes of the buffer that this reply used
  std::optional<EpuckSensors> sensors;
  std::uint8_t header = 0;  // the offending byte when malformed
};

// Parses the first reply at the start of `buffer` (a TCP stream): a 0x02
// header and 104 bytes, a lone 0x03, or a 0x01 header and an image. Any other
// first byte is malformed (the stream cannot be resynchronised).
Reply parse_reply(std::span<const std::uint8_t> buffer);

// ---- Motion-capture pose datagrams ---------------------------------------

// One tracked body: marker id, position (m, arena frame), heading (rad,
// counter-clockwise from +x) and the tracker's timestamp (s).
struct PoseRecord {
  std::int64_t marker = 0;
  Vec2 position;
  double heading = 0.0;
  double time = 0.0;
  bool operator==(const PoseRecord&) const = default;
};

constexpr std::size_t max_pose_datagram = 65507;  // bytes (the UDP limit)

// A datagram is ASCII text, one pose a line: "marker x y heading time",
// separated by spaces or tabs, lines ending in \n (a final \r is accepted).
// Empty lines and lines starting with '#' are skipped. The whole datagram is
// rejected when any line is malformed: the error names the line.
struct PoseParse {
  std::vector<PoseRecord> poses;
  std::string error;  // empty when the datagram is good
};
PoseParse parse_pose_datagram(std::string_view text);
// The line of one pose (with its \n), numbers in shortest round-trip form.
std::string format_pose_line(const PoseRecord& p);

// ---- The robots file -------------------------------------------------------

struct RobotSpec {
  std::string id;    // a name for logs and messages
  std::string host;  // IPv4 address or name
  std::uint16_t port = epuck_default_port;
  std::int64_t marker = 0;  // its body in the pose stream
};

struct BridgeSafety {
  double pose_timeout = 0.5;        // s: a robot whose pose is older is stopped
  double reply_timeout = 1.0;       // s: a robot silent this long is reconnected
  double startup_timeout = 5.0;     // s: every robot must answer within this at start-up
  double reconnect_interval = 1.0;  // s between connection attempts
};

struct RobotsFile {
  std::vector<RobotSpec> robots;             // agent i is robots[i]
  std::vector<std::int64_t> target_markers;  // target k is target_markers[k]
  std::string mocap_bind = "0.0.0.0";
  std::uint16_t mocap_port = 5005;
  BridgeSafety safety;
  std::string source;  // the file it was read from
};

// Reads a robots file (YAML). Throws ScenarioError (file:line:col, key,
// what is wrong, what is allowed) on bad input.
RobotsFile parse_robots_file(const std::string& text, const std::string& file);
RobotsFile load_robots_file(const std::string& path);

// Why `host` (a robot's address without its port) is not usable, or empty
// when it is: dotted numbers must be a valid IPv4 address; anything else a
// host name of ASCII letters, digits, '-' and '.' (labels of 1 to 63).
std::string host_problem(const std::string& host);

}  // namespace entrap

ENTRAP_PUBLIC_END
