// The JSON coefficient format of the example programs: an object with the keys of
// lithodem::weathering::coefficient_fields() plus "name" (the same keys as the library's
// key = value format, weathering/coefficient_file.hpp), and optionally those of
// optional_coefficient_fields() (the Rt/Rc range of Eq. (9); unknown when absent). Kept out of the
// library, which has no JSON dependency; read by weathering_params and by the fuzz harness
// tests/fuzz.
#ifndef LITHODEM_EXAMPLES_COEFFICIENT_JSON_HPP
#define LITHODEM_EXAMPLES_COEFFICIENT_JSON_HPP

#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>
#include <string>

#include "lithodem_include.hpp"

namespace examples {

/// A coefficient set from a JSON object with the same keys as the key = value format.
inline lithodem::weathering::macro_micro_coefficients coefficients_from_json(
    const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double (1e999)
    throw lithodem::io_error("coefficient file " + path + ": " + e.what());
  }
  if (!j.is_object()) throw lithodem::io_error("coefficient file " + path + ": not a JSON object");
  lithodem::weathering::macro_micro_coefficients c;
  std::size_t used = 0;
  if (!j.contains("name") || !j["name"].is_string())
    throw lithodem::io_error("coefficient file " + path + ": missing string key 'name'");
  c.name = j["name"].get<std::string>();
  ++used;
  for (const auto& [key, member] : lithodem::weathering::coefficient_fields()) {
    const std::string k(key);
    if (!j.contains(k) || !j[k].is_number())
      throw lithodem::io_error("coefficient file " + path + ": missing number '" + k + "'");
    c.*member = j[k].get<double>();
    ++used;
  }
  for (const auto& [key, member] : lithodem::weathering::optional_coefficient_fields()) {
    const std::string k(key);
    if (!j.contains(k)) continue;
    if (!j[k].is_number())
      throw lithodem::io_error("coefficient file " + path + ": '" + k + "' is not a number");
    c.*member = j[k].get<double>();
    ++used;
  }
  if (used != j.size()) {
    for (const auto& item : j.items()) {
      bool known = item.key() == "name";
      for (const auto& field : lithodem::weathering::coefficient_fields())
        known = known || item.key() == field.first;
      for (const auto& field : lithodem::weathering::optional_coefficient_fields())
        known = known || item.key() == field.first;
      if (!known)
        throw lithodem::io_error("coefficient file " + path + ": unknown key '" + item.key() + "'");
    }
  }
  c.validate();
  return c;
}

/// A coefficient set from \p path: JSON (an object, examples/common/coefficient_json.hpp) or
/// the library's key = value text (weathering/coefficient_file.hpp), told apart by the first
/// character. \throws io_error if it cannot be read or is malformed.
inline lithodem::weathering::macro_micro_coefficients read_coefficient_file(
    const std::string& path) {
  std::ifstream in(path);
  if (!in) throw lithodem::io_error("lithodem: cannot open the coefficient file '" + path + "'");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') return coefficients_from_json(text, path);
  return lithodem::weathering::parse_coefficients(text, path);
}

/// The JSON form of a coefficient set (the keys read by coefficients_from_json; the Rt/Rc range
/// only when the set has one). nlohmann writes doubles so that they read back exactly.
inline std::string coefficients_to_json(const lithodem::weathering::macro_micro_coefficients& c) {
  nlohmann::ordered_json j;
  j["name"] = c.name;
  for (const auto& [key, member] : lithodem::weathering::coefficient_fields())
    j[std::string(key)] = c.*member;
  if (c.has_strength_ratio_range())
    for (const auto& [key, member] : lithodem::weathering::optional_coefficient_fields())
      j[std::string(key)] = c.*member;
  return j.dump(2);
}

}  // namespace examples

#endif
