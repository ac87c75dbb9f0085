// MCAP recordings (libs/record): the paths of `trackpick log info` and `log to-mcap`. The first
// input byte picks one; the rest is the file.
//  0 read_mcap (`log info` on a .mcap): every message handed out lies on a channel defined
//    before it, with its schema when the channel names one, and the counts add up.
//  1 control_log_to_mcap (`log to-mcap`): the bytes as a control log converted to MCAP; the
//    MCAP written must read back with read_mcap.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/record/control_channels.hpp"
#include "trackpick/record/mcap.hpp"

namespace tr = trackpick::record;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto bytes = trackpick::fuzz::as_text(data + 1, size - 1);
  if (data[0] % 2 == 0) {
    const std::string path = trackpick::fuzz::write_scratch("in.mcap", bytes);
    trackpick::fuzz::expect_value_or_named_error(path, [&] {
      std::uint64_t seen = 0, payload = 0;
      const tr::McapFileInfo info = tr::read_mcap(path, [&](const tr::McapMessage& m) {
        ++seen;
        if (m.channel == nullptr) trackpick::fuzz::finding("a message without its channel");
        if ((m.channel->schema_id != 0) != (m.schema != nullptr))
          trackpick::fuzz::finding("a message's schema does not match its channel");
        for (const std::uint8_t b : m.data) payload += b;  // touch every byte handed out
      });
      if (seen != info.messages) trackpick::fuzz::finding("message callback count != messages");
      std::uint64_t sum = 0;
      for (const auto& [id, n] : info.message_counts) sum += n;
      if (sum != info.messages) trackpick::fuzz::finding("per-channel counts != messages");
      (void)payload;
    });
  } else {
    const std::string in = trackpick::fuzz::write_scratch("control.tplog", bytes);
    const std::string out = trackpick::fuzz::scratch_dir() + "/control.mcap";
    bool converted = false;
    trackpick::fuzz::expect_value_or_named_error(in, [&] {
      (void)tr::control_log_to_mcap(in, out, 1000.0);
      converted = true;
    });
    if (converted) {
      try {
        (void)tr::read_mcap(out);
      } catch (const std::exception& e) {
        trackpick::fuzz::finding(std::string("the MCAP written does not read back: ") + e.what());
      }
    }
  }
  return 0;
}
