#include "app/viewer/script.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/viewer/views.h"

namespace fdof::view {
namespace {

std::vector<std::string> split_words(std::string_view line) {
  std::vector<std::string> words;
  std::istringstream in{std::string(line)};
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Whole-string number parses: "2x" or "" are errors, not 2 or 0.
std::optional<double> parse_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}
std::optional<int> parse_int(const std::string& s) {
  const std::optional<double> v = parse_number(s);
  if (!v || *v != std::floor(*v) || std::fabs(*v) > 2.0e9) return std::nullopt;
  return int(*v);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower((unsigned char)s[s.size() - suffix.size() + i]) != suffix[i]) return false;
  return true;
}

struct SetRule {
  const char* key;
  bool integer;
  double min, max;
  const char* meaning;
};
constexpr SetRule kSetRules[] = {
    {"focus", false, 1e-6, 1e9, "a focus distance > 0 metres"},
    {"fstop", false, 1e-6, 1e6, "an f-number > 0"},
    {"aperture", false, 0.0, 1e6, "an aperture diameter >= 0 metres (0 = pinhole)"},
    {"blades", true, 0, 12, "0 (a disk) or 3 to 12 blades"},
    {"rotation", false, -1e6, 1e6, "a blade rotation in degrees"},
    {"bounces", true, 0, 64, "0 to 64 bounces"},
    {"spp", true, 1, 1 << 20, "a sample budget of 1 to 1048576 spp"},
    {"seed", true, 0, 2e9, "a seed >= 0"},
    {"exposure", false, -40, 40, "an exposure of -40 to 40 EV"},
    {"target-error", false, 1e-6, 1e9, "a target relative error > 0 (method fourier)"},
    {"max-image-spp", false, 1.0 / 256.0, 64, "N_s, image samples per pixel at most: 1/256 to 64 (method fourier)"},
    {"max-lens-spp", true, 1, 1 << 16, "N_l, lens samples per image sample at most: 1 to 65536 (method fourier)"},
    {"overlay", true, 0, 1, "0 or 1 (the sample overlay off or on)"},
    {"refinement", true, 0, 1, "0 or 1 (method fourier's refinement off or on)"},
};

ParsedLine bad(std::string why) { return ParsedLine{std::nullopt, std::move(why)}; }

bool ends_with_exr(const std::string& p) {
  return p.size() > 4 && (p.compare(p.size() - 4, 4, ".exr") == 0 || p.compare(p.size() - 4, 4, ".EXR") == 0);
}

ParsedLine parse_set(const std::vector<std::string>& w, ScriptCommand c) {
  if (w.size() != 3) return bad("'set' needs a parameter and a value, e.g. 'set focus 2.5'");
  for (const SetRule& r : kSetRules) {
    if (w[1] != r.key) continue;
    const std::optional<double> v = r.integer ? [&]() -> std::optional<double> {
      const auto i = parse_int(w[2]);
      return i ? std::optional<double>(*i) : std::nullopt;
    }() : parse_number(w[2]);
    const bool blade_gap = std::string(r.key) == "blades" && v && (*v == 1 || *v == 2);
    if (!v || *v < r.min || *v > r.max || blade_gap)
      return bad("'set " + w[1] + "' needs " + r.meaning + ", got '" + w[2] + "'");
    c.op = ScriptOp::set;
    c.key = w[1];
    c.value = *v;
    return ParsedLine{c, ""};
  }
  std::string keys;
  for (const SetRule& r : kSetRules) keys += std::string(keys.empty() ? "" : ", ") + r.key;
  return bad("unknown parameter '" + w[1] + "' (one of " + keys + ")");
}

}  // namespace

ParsedLine parse_script_line(std::string_view line, int line_number) {
  const size_t hash = line.find('#');
  const std::vector<std::string> w = split_words(line.substr(0, hash));
  if (w.empty()) return {};
  ScriptCommand c;
  c.line = line_number;
  const std::string& op = w[0];
  if (op == "set") return parse_set(w, c);
  if (op == "reference") {
    if (w.size() != 2 || !ends_with_exr(w[1])) return bad("'reference' needs one .exr path (without spaces)");
    c.op = ScriptOp::reference;
    c.path = w[1];
    return ParsedLine{c, ""};
  }
  if (op == "open") {
    if (w.size() != 2) return bad("'open' needs one scene path (without spaces)");
    c.op = ScriptOp::open;
    c.path = w[1];
    return ParsedLine{c, ""};
  }
  if (op == "method") {
    if (w.size() != 2 || !method_from_name(w[1]) || !viewer_supports(*method_from_name(w[1])))
      return bad("'method' needs stratified or fourier");
    c.op = ScriptOp::method;
    c.key = w[1];
    return ParsedLine{c, ""};
  }
  if (op == "view") {
    if (w.size() != 2 || find_view(w[1]) < 0) {
      std::string names;
      for (const ViewInfo& v : kViews) names += std::string(names.empty() ? "" : "|") + v.name;
      return bad("'view' needs one of " + names);
    }
    c.op = ScriptOp::view;
    c.key = w[1];
    return ParsedLine{c, ""};
  }
  if (op == "click") {
    const auto x = w.size() == 3 ? parse_int(w[1]) : std::nullopt;
    const auto y = w.size() == 3 ? parse_int(w[2]) : std::nullopt;
    if (!x || !y || *x < 0 || *y < 0) return bad("'click' needs an image pixel X Y (integers >= 0)");
    c.op = ScriptOp::click;
    c.x = *x;
    c.y = *y;
    return ParsedLine{c, ""};
  }
  if (op == "wait") {
    if (w.size() == 3 && w[1] == "passes") {
      const auto n = parse_int(w[2]);
      if (!n || *n < 1) return bad("'wait passes' needs a number of passes >= 1");
      c.op = ScriptOp::wait_passes;
      c.value = *n;
      return ParsedLine{c, ""};
    }
    if (w.size() == 3 && w[1] == "seconds") {
      const auto s = parse_number(w[2]);
      if (!s || *s < 0) return bad("'wait seconds' needs a duration >= 0");
      c.op = ScriptOp::wait_seconds;
      c.value = *s;
      return ParsedLine{c, ""};
    }
    if ((w.size() == 3 || w.size() == 4) && w[1] == "file") {
      const auto s = w.size() == 4 ? parse_number(w[3]) : std::optional<double>(120.0);
      if (!s || !(*s > 0)) return bad("'wait file PATH S' needs a timeout S > 0 seconds");
      c.op = ScriptOp::wait_file;
      c.path = w[2];
      c.value = *s;
      return ParsedLine{c, ""};
    }
    return bad("'wait' needs 'passes N', 'seconds S' or 'file PATH [S]'");
  }
  if (op == "screenshot" || op == "export") {
    const bool shot = op == "screenshot";
    const std::string ext = shot ? ".png" : ".exr";
    if (w.size() != 2 || !ends_with(w[1], ext)) return bad("'" + op + "' needs one path ending in " + ext);
    c.op = shot ? ScriptOp::screenshot : ScriptOp::export_exr;
    c.path = w[1];
    return ParsedLine{c, ""};
  }
  if (op == "quit") {
    if (w.size() != 1) return bad("'quit' takes no argument");
    c.op = ScriptOp::quit;
    return ParsedLine{c, ""};
  }
  return bad("unknown command '" + op + "'");
}

std::string script_error(const std::string& file, int line, const std::string& why) {
  return "script " + file + (line > 0 ? ":" + std::to_string(line) : "") + ": error: " + why;
}

std::vector<ScriptCommand> parse_script(std::string_view text, const std::string& file) {
  std::vector<ScriptCommand> out;
  int number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++number;
    ParsedLine p = parse_script_line(line, number);
    if (!p.error.empty()) throw ScriptError(script_error(file, number, p.error));
    if (p.command) out.push_back(*p.command);
    start = end + 1;
  }
  return out;
}

std::vector<ScriptCommand> load_script(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScriptError(script_error(path, 0, "cannot read the file"));
  std::ostringstream text;
  text << in.rdbuf();
  return parse_script(text.str(), path);
}

ScriptRunner::ScriptRunner(std::string file, std::vector<ScriptCommand> commands)
    : file_(std::move(file)), commands_(std::move(commands)) {}

std::string ScriptRunner::step(ScriptHost& host, double now_seconds) {
  if (done()) return "";
  const ScriptCommand& c = commands_[next_];
  std::string why;
  switch (c.op) {
    case ScriptOp::wait_passes:
      if (!host.passes_reached(int(c.value))) return "";
      break;
    case ScriptOp::wait_seconds:
      if (wait_started_ < 0.0) wait_started_ = now_seconds;
      if (now_seconds - wait_started_ < c.value) return "";
      wait_started_ = -1.0;
      break;
    case ScriptOp::wait_file:
      if (wait_started_ < 0.0) wait_started_ = now_seconds;
      if (!std::filesystem::exists(c.path)) {
        if (now_seconds - wait_started_ < c.value) return "";
        why = "'" + c.path + "' did not appear within " + std::to_string(int(c.value)) + " s";
      }
      wait_started_ = -1.0;
      break;
    case ScriptOp::set: why = host.set_parameter(c.key, c.value); break;
    case ScriptOp::view: why = host.set_view(c.key); break;
    case ScriptOp::method: why = host.set_method(c.key); break;
    case ScriptOp::open: why = host.open_scene(c.path); break;
    case ScriptOp::reference: why = host.load_reference(c.path); break;
    case ScriptOp::click: why = host.click(c.x, c.y); break;
    case ScriptOp::screenshot: why = host.screenshot(c.path, c.line); break;
    case ScriptOp::export_exr: why = host.export_exr(c.path, c.line); break;
    case ScriptOp::quit: host.quit(); break;
  }
  ++next_;
  return why.empty() ? "" : script_error(file_, c.line, why);
}

}  // namespace fdof::view
