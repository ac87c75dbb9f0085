#pragma once
/// @file Type-checked numbers out of a JSON header (the verifier model, its skew sidecar and the
/// grasp dataset manifest). nlohmann's `get<T>()` and its implicit conversions turn any JSON
/// number into any arithmetic type with a plain cast: a field holding 4.6e19 or 1e300 where a
/// count is expected is a float-to-integer conversion out of range, undefined behaviour
/// (UBSan, nlohmann/detail/conversions/from_json.hpp:67; tests/fuzz/regression/verifier_model/
/// ubsan_from_json.bin). These refuse a value of the wrong kind or out of the target's range
/// with nlohmann's own exception types, which the loaders already turn into an error naming the
/// file.
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

namespace trackpick::grasp::detail {

/// `j` as T: for an integer T only a JSON integer within T's range, for a floating-point T any
/// JSON number (every int64, uint64 and double converts to double without undefined behaviour).
template <class T>
T json_number(const nlohmann::json& j) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
  using json = nlohmann::json;
  if constexpr (std::is_floating_point_v<T>) {
    static_assert(std::is_same_v<T, double>, "read as double, then narrow with a range check");
    if (!j.is_number())
      throw json::type_error::create(302, std::string("expected a number, got ") + j.type_name(),
                                     &j);
    return j.get<double>();
  } else {
    if (!j.is_number_integer())  // (true for signed and unsigned JSON integers, not for floats)
      throw json::type_error::create(302,
                                     std::string("expected an integer, got ") +
                                         (j.is_number() ? "a fraction or exponent" : j.type_name()),
                                     &j);
    constexpr auto hi = static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    const auto out_of_range = [&j](const std::string& v) {
      return json::out_of_range::create(406, "integer " + v + " out of range", &j);
    };
    if (j.is_number_unsigned()) {
      const std::uint64_t v = j.get<std::uint64_t>();
      if constexpr (hi < std::numeric_limits<std::uint64_t>::max()) {
        if (v > hi) throw out_of_range(std::to_string(v));
      }
      return static_cast<T>(v);
    }
    const std::int64_t v = j.get<std::int64_t>();  // (the parser stores negative integers so)
    if constexpr (std::is_signed_v<T>) {
      if constexpr (sizeof(T) < sizeof(std::int64_t)) {
        if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
            v > static_cast<std::int64_t>(hi))
          throw out_of_range(std::to_string(v));
      }
    } else {
      if (v < 0) throw out_of_range(std::to_string(v));
      if constexpr (hi < static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        if (static_cast<std::uint64_t>(v) > hi) throw out_of_range(std::to_string(v));
      }
    }
    return static_cast<T>(v);
  }
}

/// A JSON array of numbers, each checked as by json_number.
template <class T>
std::vector<T> json_numbers(const nlohmann::json& j) {
  if (!j.is_array())
    throw nlohmann::json::type_error::create(
        302, std::string("expected an array, got ") + j.type_name(), &j);
  std::vector<T> out;
  out.reserve(j.size());
  for (const auto& e : j) out.push_back(json_number<T>(e));
  return out;
}

/// `o[key]` as by json_number when present, else `fallback` (nlohmann's `value()`, checked).
template <class T>
T json_number_or(const nlohmann::json& o, const char* key, T fallback) {
  if (!o.is_object() || !o.contains(key)) return fallback;
  return json_number<T>(o.at(key));
}

}  // namespace trackpick::grasp::detail
