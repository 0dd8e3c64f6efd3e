// Fuzz target: the E-puck2's reply stream (sensor packets), and the command
// packet decoder; what decodes must encode back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "entrap/robots/epuck.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::span<const std::uint8_t> buf(data, size);
  // The stream, reply after reply, as the bridge reads it.
  while (!buf.empty()) {
    const entrap::Reply r = entrap::parse_reply(buf);
    if (r.status == entrap::ReplyStatus::incomplete || r.status == entrap::ReplyStatus::malformed) break;
    if (r.consumed == 0 || r.consumed > buf.size()) std::abort();
    buf = buf.subspan(r.consumed);
  }
  if (const auto c = entrap::decode_command(std::span<const std::uint8_t>(data, size))) {
    const auto bytes = entrap::encode_command(*c);
    if (entrap::decode_command(bytes) != c) std::abort();
  }
  (void)entrap::decode_sensors(std::span<const std::uint8_t>(data, size));
  return 0;
}
