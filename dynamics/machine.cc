#include "dynamics/machine.h"

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "dynamics/model.h"

namespace trowel::dynamics {
namespace {

using nlohmann::json;

std::string Number(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// Fails with a message naming the key.
bool Fail(std::string* error, const std::string& key, const std::string& what) {
  // The key may come from the file (an unknown key): escaped as JSON writes it, so that a
  // newline in it cannot break the message into two lines (found by the machine-reader fuzzer).
  const std::string quoted = json(key).dump(-1, ' ', false, json::error_handler_t::replace);
  if (error) *error = "machine profile key " + quoted + ": " + what;
  return false;
}

bool CheckPositive(std::string* error, const std::string& key, double v) {
  if (!std::isfinite(v)) return Fail(error, key, "must be a finite number, got " + Number(v));
  if (!(v > 0.0)) return Fail(error, key, "must be greater than 0, got " + Number(v));
  return true;
}

bool CheckNonNegative(std::string* error, const std::string& key, double v) {
  if (!std::isfinite(v)) return Fail(error, key, "must be a finite number, got " + Number(v));
  if (v < 0.0) return Fail(error, key, "must not be negative, got " + Number(v));
  return true;
}

// Reads one number at key into *out; the key must be present and hold a number.
bool ReadNumber(const json& object, const std::string& prefix, const std::string& key, double* out,
                std::string* error) {
  const std::string full = prefix + key;
  const auto it = object.find(key);
  if (it == object.end()) return Fail(error, full, "missing");
  if (!it->is_number())
    return Fail(error, full, "must be a number, got " + std::string(it->type_name()));
  *out = it->get<double>();
  return true;
}

// Unknown keys are errors, so a misspelt key is never silently ignored.
bool CheckKeys(const json& object, const std::string& prefix, const std::set<std::string>& known,
               std::string* error) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (!known.count(it.key())) return Fail(error, prefix + it.key(), "unknown key");
  }
  return true;
}

// The DOM parser, also tracking the key path being read, so that a number too large for a
// double (nlohmann reports "number overflow") is reported against the key that holds it.
class KeyTrackingParser : public nlohmann::detail::json_sax_dom_parser<json> {
 public:
  using Base = nlohmann::detail::json_sax_dom_parser<json>;
  explicit KeyTrackingParser(json& root) : Base(root, /*allow_exceptions=*/false) {}

  bool start_object(std::size_t elements) {
    path_.emplace_back();
    return Base::start_object(elements);
  }
  bool end_object() {
    path_.pop_back();
    return Base::end_object();
  }
  bool key(std::string& name) {
    if (!path_.empty()) path_.back() = name;
    return Base::key(name);
  }
  template <class Exception>
  bool parse_error(std::size_t position, const std::string& token, const Exception& e) {
    overflow_ = (e.id == 406);
    message_ = e.what();
    failed_key_.clear();
    for (const std::string& part : path_) {
      if (part.empty()) continue;
      failed_key_ += (failed_key_.empty() ? "" : ".") + part;
    }
    return Base::parse_error(position, token, e);
  }

  bool overflow() const { return overflow_; }
  const std::string& failed_key() const { return failed_key_; }
  const std::string& message() const { return message_; }

 private:
  std::vector<std::string> path_;
  bool overflow_ = false;
  std::string failed_key_;
  std::string message_;
};

}  // namespace

double Machine::YawInertia() const {
  if (yaw_inertia_kg_m2) return *yaw_inertia_kg_m2;
  const double l = disc_half_spacing_m, r2 = ring_outer_radius_m;
  return mass_kg * (l * l + 0.5 * r2 * r2);
}

bool ValidateMachine(const Machine& m, std::string* error) {
  if (!CheckPositive(error, "mass_kg", m.mass_kg)) return false;
  if (m.yaw_inertia_kg_m2 && !CheckPositive(error, "yaw_inertia_kg_m2", *m.yaw_inertia_kg_m2))
    return false;
  if (!CheckPositive(error, "ring_inner_radius_m", m.ring_inner_radius_m)) return false;
  if (!CheckPositive(error, "ring_outer_radius_m", m.ring_outer_radius_m)) return false;
  if (m.ring_inner_radius_m >= m.ring_outer_radius_m)
    return Fail(error, "ring_inner_radius_m",
                "must be smaller than ring_outer_radius_m (" + Number(m.ring_inner_radius_m) +
                    " >= " + Number(m.ring_outer_radius_m) + ")");
  if (!CheckPositive(error, "disc_half_spacing_m", m.disc_half_spacing_m)) return false;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(m.disc_speed_radps[i]))
      return Fail(error, "disc_speed_radps", "must hold finite numbers");
  }
  if (m.disc_speed_radps[0] == 0.0 || m.disc_speed_radps[1] == 0.0)
    return Fail(error, "disc_speed_radps",
                "disc speeds must not be zero (a still disc does not drive)");
  if (Sign(m.disc_speed_radps[0]) == Sign(m.disc_speed_radps[1]))
    return Fail(error, "disc_speed_radps",
                "the two discs must counter-rotate (speeds of opposite sign), got " +
                    Number(m.disc_speed_radps[0]) + " and " + Number(m.disc_speed_radps[1]));
  const Mortar& mo = m.mortar;
  if (!CheckPositive(error, "mortar.stiffness_n_per_m3", mo.stiffness_n_per_m3)) return false;
  if (!CheckPositive(error, "mortar.friction", mo.friction)) return false;
  if (!CheckNonNegative(error, "mortar.steel_surface_energy_j_per_m2",
                        mo.steel_surface_energy_j_per_m2))
    return false;
  if (!CheckNonNegative(error, "mortar.mortar_surface_energy_j_per_m2",
                        mo.mortar_surface_energy_j_per_m2))
    return false;
  if (!CheckNonNegative(error, "mortar.asperity_radius_m", mo.asperity_radius_m)) return false;
  if (!CheckNonNegative(error, "mortar.stick_ratio", mo.stick_ratio)) return false;
  if (mo.stick_ratio > 1.0)
    return Fail(error, "mortar.stick_ratio",
                "must not exceed 1 (stick zone inside the contact), got " + Number(mo.stick_ratio));
  if (!CheckPositive(error, "tilt_limit_rad", m.tilt_limit_rad)) return false;
  const double max_tilt = MaxModelTilt(m, mo.stiffness_n_per_m3);
  if (m.tilt_limit_rad >= max_tilt)
    return Fail(error, "tilt_limit_rad",
                "must be below the model's limit theta_max = " + Number(max_tilt) + " rad (" +
                    Number(max_tilt * 180.0 / kPi) + " deg) for this mortar, got " +
                    Number(m.tilt_limit_rad) + " rad: past theta_max the ring lifts off");
  return true;
}

std::optional<Machine> ParseMachineJson(const std::string& text, std::string* error) {
  json doc;
  KeyTrackingParser parser(doc);
  if (!json::sax_parse(text, &parser) || doc.is_discarded()) {
    if (parser.overflow() && !parser.failed_key().empty()) {
      Fail(error, parser.failed_key(), "must be a finite number, got one too large for a double");
    } else if (error) {
      *error = "machine profile is not valid JSON: " + parser.message();
    }
    return std::nullopt;
  }
  if (!doc.is_object()) {
    if (error) *error = "machine profile must be a JSON object";
    return std::nullopt;
  }
  Machine m;
  const std::set<std::string> top = {"name",
                                     "mass_kg",
                                     "yaw_inertia_kg_m2",
                                     "ring_inner_radius_m",
                                     "ring_outer_radius_m",
                                     "disc_half_spacing_m",
                                     "disc_speed_radps",
                                     "tilt_limit_rad",
                                     "mortar"};
  if (!CheckKeys(doc, "", top, error)) return std::nullopt;
  if (doc.contains("name")) {
    if (!doc["name"].is_string()) {
      Fail(error, "name", "must be a string");
      return std::nullopt;
    }
    m.name = doc["name"].get<std::string>();
  }
  if (!ReadNumber(doc, "", "mass_kg", &m.mass_kg, error)) return std::nullopt;
  if (!doc.contains("yaw_inertia_kg_m2")) {
    Fail(error, "yaw_inertia_kg_m2", "missing (null means m*(L^2 + R2^2/2))");
    return std::nullopt;
  }
  if (!doc["yaw_inertia_kg_m2"].is_null()) {
    double inertia = 0.0;
    if (!ReadNumber(doc, "", "yaw_inertia_kg_m2", &inertia, error)) return std::nullopt;
    m.yaw_inertia_kg_m2 = inertia;
  }
  if (!ReadNumber(doc, "", "ring_inner_radius_m", &m.ring_inner_radius_m, error))
    return std::nullopt;
  if (!ReadNumber(doc, "", "ring_outer_radius_m", &m.ring_outer_radius_m, error))
    return std::nullopt;
  if (!ReadNumber(doc, "", "disc_half_spacing_m", &m.disc_half_spacing_m, error))
    return std::nullopt;
  if (!ReadNumber(doc, "", "tilt_limit_rad", &m.tilt_limit_rad, error)) return std::nullopt;
  {
    const auto it = doc.find("disc_speed_radps");
    if (it == doc.end()) {
      Fail(error, "disc_speed_radps", "missing");
      return std::nullopt;
    }
    if (!it->is_array() || it->size() != 2 || !(*it)[0].is_number() || !(*it)[1].is_number()) {
      Fail(error, "disc_speed_radps", "must be an array of two numbers [left, right]");
      return std::nullopt;
    }
    m.disc_speed_radps = {(*it)[0].get<double>(), (*it)[1].get<double>()};
  }
  const auto mortar = doc.find("mortar");
  if (mortar == doc.end()) {
    Fail(error, "mortar", "missing");
    return std::nullopt;
  }
  if (!mortar->is_object()) {
    Fail(error, "mortar", "must be an object");
    return std::nullopt;
  }
  const std::set<std::string> mortar_keys = {"stiffness_n_per_m3",
                                             "friction",
                                             "steel_surface_energy_j_per_m2",
                                             "mortar_surface_energy_j_per_m2",
                                             "asperity_radius_m",
                                             "stick_ratio"};
  if (!CheckKeys(*mortar, "mortar.", mortar_keys, error)) return std::nullopt;
  Mortar& mo = m.mortar;
  if (!ReadNumber(*mortar, "mortar.", "stiffness_n_per_m3", &mo.stiffness_n_per_m3, error) ||
      !ReadNumber(*mortar, "mortar.", "friction", &mo.friction, error) ||
      !ReadNumber(*mortar, "mortar.", "steel_surface_energy_j_per_m2",
                  &mo.steel_surface_energy_j_per_m2, error) ||
      !ReadNumber(*mortar, "mortar.", "mortar_surface_energy_j_per_m2",
                  &mo.mortar_surface_energy_j_per_m2, error) ||
      !ReadNumber(*mortar, "mortar.", "asperity_radius_m", &mo.asperity_radius_m, error) ||
      !ReadNumber(*mortar, "mortar.", "stick_ratio", &mo.stick_ratio, error))
    return std::nullopt;
  if (!ValidateMachine(m, error)) return std::nullopt;
  return m;
}

std::optional<Machine> ReadMachineFile(const std::string& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = path + ": cannot open machine profile";
    return std::nullopt;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  std::string message;
  auto machine = ParseMachineJson(buffer.str(), &message);
  if (!machine && error) *error = path + ": " + message;
  return machine;
}

std::string MachineToJson(const Machine& m) {
  // nlohmann::ordered_json keeps the key order of docs/formats.md.
  nlohmann::ordered_json doc;
  doc["name"] = m.name;
  doc["mass_kg"] = m.mass_kg;
  doc["yaw_inertia_kg_m2"] = m.yaw_inertia_kg_m2 ? nlohmann::ordered_json(*m.yaw_inertia_kg_m2)
                                                 : nlohmann::ordered_json(nullptr);
  doc["ring_inner_radius_m"] = m.ring_inner_radius_m;
  doc["ring_outer_radius_m"] = m.ring_outer_radius_m;
  doc["disc_half_spacing_m"] = m.disc_half_spacing_m;
  doc["disc_speed_radps"] = {m.disc_speed_radps[0], m.disc_speed_radps[1]};
  doc["tilt_limit_rad"] = m.tilt_limit_rad;
  doc["mortar"] = {{"stiffness_n_per_m3", m.mortar.stiffness_n_per_m3},
                   {"friction", m.mortar.friction},
                   {"steel_surface_energy_j_per_m2", m.mortar.steel_surface_energy_j_per_m2},
                   {"mortar_surface_energy_j_per_m2", m.mortar.mortar_surface_energy_j_per_m2},
                   {"asperity_radius_m", m.mortar.asperity_radius_m},
                   {"stick_ratio", m.mortar.stick_ratio}};
  return doc.dump(2) + "\n";
}

}  // namespace trowel::dynamics
