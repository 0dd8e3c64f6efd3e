// Fuzz target: the motion-capture pose datagram; a good datagram must
// format and parse back to the same poses.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "entrap/robots/epuck.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > entrap::max_pose_datagram) return 0;
  const entrap::PoseParse p = entrap::parse_pose_datagram(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!p.error.empty()) return 0;
  std::string again;
  for (const auto& pose : p.poses) again += entrap::format_pose_line(pose);
  const entrap::PoseParse q = entrap::parse_pose_datagram(again);
  if (!q.error.empty() || q.poses != p.poses) std::abort();
  return 0;
}
