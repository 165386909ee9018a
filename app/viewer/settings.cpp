#include "app/viewer/settings.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/viewer/views.h"
#include "core/exr_io.h"

namespace fdof::view {

void keep_lens_valid(ViewerControls& c, float fallback_focus_m) {
  if (!std::isfinite(c.focus_m) || !(c.focus_m > 0.0f)) c.focus_m = fallback_focus_m;
  c.focus_m = std::clamp(c.focus_m, kMinTypedFocus, kMaxTypedFocus);
  c.fstop = std::isfinite(c.fstop) ? std::clamp(c.fstop, kMinTypedFstop, kMaxTypedFstop) : ViewerControls().fstop;
}

void remember_recent(ViewerControls& controls, const std::string& path) {
  auto& r = controls.recent;
  r.erase(std::remove(r.begin(), r.end(), path), r.end());
  r.insert(r.begin(), path);
  if (r.size() > kMaxRecent) r.resize(kMaxRecent);
}

std::string settings_path() {
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) return std::string(xdg) + "/fdof/viewer.conf";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.config/fdof/viewer.conf";
  return "";
}

std::string format_settings(const ViewerControls& c) {
  std::ostringstream out;
  const MethodLabel* method = nullptr;
  for (const MethodLabel& l : method_labels())
    if (l.method == c.method) method = &l;
  out << "method " << (method ? method->name : "fourier") << "\n";
  out << "target-error " << c.target_error << "\n";
  out << "max-image-spp " << c.max_image_spp << "\n";
  out << "max-lens-spp " << c.max_lens_spp << "\n";
  out << "bounces " << c.bounces << "\n";
  out << "max-spp " << c.max_spp << "\n";
  out << "view " << kViews[std::clamp(c.view, 0, kViewCount - 1)].name << "\n";
  out << "exposure " << c.exposure_ev << "\n";
  out << "tonemap " << (c.tonemap ? 1 : 0) << "\n";
  out << "overlay " << (c.sample_overlay ? 1 : 0) << "\n";
  out << "refinement " << (c.refinement ? 1 : 0) << "\n";
  for (const std::string& r : c.recent)
    if (r.find('\n') == std::string::npos) out << "recent " << r << "\n";
  return out.str();
}

void parse_settings(const std::string& text, ViewerControls& c) {
  std::istringstream lines(text);
  std::vector<std::string> recent;
  for (std::string line; std::getline(lines, line);) {
    // `key value`; the value is the rest of the line (a recent scene's path may hold spaces).
    const size_t space = line.find(' ');
    if (space == std::string::npos) continue;
    const std::string key = line.substr(0, space), value = line.substr(space + 1);
    char* end = nullptr;
    const double number = std::strtod(value.c_str(), &end);
    const bool numeric = !value.empty() && end && *end == '\0' && std::isfinite(number);
    if (key == "recent") {
      if (!value.empty() && recent.size() < kMaxRecent) recent.push_back(value);
    } else if (key == "method") {
      if (const auto m = method_from_name(value); m && viewer_supports(*m)) c.method = *m;
    } else if (key == "view") {
      // Not a view of the difference to a reference: the reference is not saved, and the
      // viewer would start on a view with no data.
      if (const int i = find_view(value); i >= 0 && value != "difference" && value != "relerror") c.view = i;
    } else if (!numeric) {
      continue;
    } else if (key == "target-error" && number > 0.0 && number <= 1.0) {
      c.target_error = float(number);
    } else if (key == "max-image-spp" && number >= 1.0 / 256.0 && number <= 64.0) {
      c.max_image_spp = float(number);
    } else if (key == "max-lens-spp" && number >= 1 && number <= (1 << 16)) {
      c.max_lens_spp = int(number);
    } else if (key == "bounces" && number >= 0 && number <= 16) {
      c.bounces = int(number);
    } else if (key == "max-spp" && number >= 1 && number <= (1 << 20)) {
      c.max_spp = int(number);
    } else if (key == "exposure" && std::abs(number) <= 40.0) {  // settings of before: +-40 EV
      c.exposure_ev = std::clamp(float(number), -kMaxExposureEv, kMaxExposureEv);
    } else if (key == "tonemap") {
      c.tonemap = number != 0.0;
    } else if (key == "overlay") {
      c.sample_overlay = number != 0.0;
    } else if (key == "refinement") {
      c.refinement = number != 0.0;
    }
  }
  if (!recent.empty()) c.recent = recent;
}

void load_settings(ViewerControls& controls) {
  const std::string path = settings_path();
  if (path.empty()) return;
  std::ifstream in(path);
  if (!in) return;
  std::stringstream text;
  text << in.rdbuf();
  parse_settings(text.str(), controls);
}

std::string save_settings(const ViewerControls& controls) {
  const std::string path = settings_path();
  if (path.empty()) return "no settings folder (neither XDG_CONFIG_HOME nor HOME is set)";
  try {
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    write_atomically(path, [&](const std::string& temp) {
      std::ofstream out(temp);
      out << format_settings(controls);
      if (!out) throw std::runtime_error("cannot write " + temp);
    });
  } catch (const std::exception& e) {
    return std::string("could not save the settings: ") + e.what();
  }
  return "";
}

}  // namespace fdof::view
