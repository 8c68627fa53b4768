#include "simplebgc_section.hpp"

#include <array>

#include "qservo/config/yaml_fields.hpp"

namespace qservo::host {

simplebgc::Mapping parse_simplebgc(const YAML::Node& root, const YAML::Node& node, const std::string& file,
                                   const DeviceModel& model) {
  static constexpr std::array<const char*, simplebgc::kAxes> kAxes = {"roll", "pitch", "yaw"};
  if (!node.IsMap())
    fail_at_node(node, file, "simplebgc", "expected {roll: JOINT, pitch: JOINT, yaw: JOINT, signs: {...}}");
  FieldReader r(node, file, "simplebgc");
  simplebgc::Mapping m;
  for (std::size_t c = 0; c < kAxes.size(); ++c) {
    const std::string name = r.text(kAxes[c]);
    std::size_t j = 0;
    while (j < model.axes.size() && model.axes[j].name != name) ++j;
    if (j == model.axes.size()) {
      std::string known;
      for (const AxisSpec& a : model.axes) known += (known.empty() ? "" : ", ") + a.name;
      r.fail_at(kAxes[c], "no joint named '" + name + "' (the device's joints: " + known + ")");
    }
    m.joint[c] = j;
  }
  if (r.has("signs")) {
    FieldReader s(r.node("signs"), file, "simplebgc.signs");
    for (std::size_t c = 0; c < kAxes.size(); ++c) {
      const long long v = s.integer_or(kAxes[c], 1);
      if (v != 1 && v != -1) s.fail_at(kAxes[c], "must be 1 or -1 (controller angle = sign × joint angle)");
      m.sign[c] = static_cast<int>(v);
    }
    s.finish();
  }
  r.finish();
  // The rules (each joint once, no continuous joint, what an int16 holds) live in core.
  auto valid = simplebgc::validate(m, model);
  if (!valid) {
    const Error& e = valid.error();
    // Axis findings ("axes[0].continuous") are the file's; the rest are inside the section.
    if (e.field.rfind("axes", 0) == 0) fail_located(root, file, e);
    fail_located(root, file, e.within("simplebgc"));
  }
  return *valid;
}

}  // namespace qservo::host
