#include "trackpick/drivers/register_bytes.hpp"

#include <algorithm>

namespace trackpick::drivers {

void registers_to_bytes(std::span<const std::uint16_t> regs,
                        std::span<std::uint8_t> bytes) noexcept {
  const std::size_t n = std::min(regs.size(), bytes.size() / 2);
  for (std::size_t i = 0; i < n; ++i) {
    bytes[2 * i] = static_cast<std::uint8_t>(regs[i] >> 8);
    bytes[2 * i + 1] = static_cast<std::uint8_t>(regs[i] & 0xFF);
  }
}

void bytes_to_registers(std::span<const std::uint8_t> bytes,
                        std::span<std::uint16_t> regs) noexcept {
  const std::size_t n = std::min(regs.size(), bytes.size() / 2);
  for (std::size_t i = 0; i < n; ++i)
    regs[i] = static_cast<std::uint16_t>((bytes[2 * i] << 8) | bytes[2 * i + 1]);
}

}  // namespace trackpick::drivers
