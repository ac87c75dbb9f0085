#pragma once
/// @file Modbus registers <-> wire bytes: a register carries two bytes, high byte first.
#include <cstdint>
#include <span>

namespace trackpick::drivers {

/// Copies min(regs.size(), bytes.size() / 2) registers. No allocation, never throws.
void registers_to_bytes(std::span<const std::uint16_t> regs,
                        std::span<std::uint8_t> bytes) noexcept;
void bytes_to_registers(std::span<const std::uint8_t> bytes,
                        std::span<std::uint16_t> regs) noexcept;

}  // namespace trackpick::drivers
