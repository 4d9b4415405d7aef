#pragma once
// One description per configuration struct, in the manner of Drake's Serialize with
// DRAKE_NVP: each struct lists its fields once, by name, in
//
//   template <typename Visitor>
//   void Describe(Visitor& v) {
//     v("rotation_deg", rotation_deg);
//     v("axis_T", axis_T);
//   }
//
// and that list drives everything that names a field: record JSON, sweep specs (with
// JSON-path errors and the allowed keys), command-line overrides (--param a.b=value) and
// the parameters that tell one controller variant from another in summaries
// (json_archive.h). A field's doc ends in its range ("σ of the noise, px; [0, 20]",
// parameter_range.h's grammar), and that one statement is what reading enforces, what
// describe and the docs print and what ValidateConfig checks of a struct made in code;
// the struct's Validate() keeps only what relates its fields to each other (the
// range's ", QUALIFIER").
//
// A field may also be read under a short name a spec uses ("axis" for "axis_T"):
// v.Alias("axis", "axis_T") before the field; it is always written under its own name.
//
// Field types a description may use: bool, int, uint64_t, double, std::string,
// Eigen column vectors of doubles (Vector2d, Vector3d, Vector6d), and structs that have a
// Describe of their own (written as nested objects).

namespace servobench {

/// Calls config.Validate() when the struct has one (the readers validate after reading).
template <typename T>
auto ValidateIfAny(const T& config, int) -> decltype(config.Validate(), void()) {
  config.Validate();
}
template <typename T>
void ValidateIfAny(const T&, long) {}

}  // namespace servobench
