// Scripted viewer runs (tests drive the viewer with these): one command per line, blank lines
// and # comments allowed. The parser is pure; the runner advances one command per UI frame and
// talks to the viewer through ScriptHost, so neither needs GL.
//
//   set focus D | set fstop N | set aperture A | set blades N | set rotation DEG
//   set bounces N | set spp N | set seed N | set exposure EV
//   set target-error E | set max-image-spp NS | set max-lens-spp NL | set overlay 0|1
//   view beauty|depth            click X Y (focus on the surface at image pixel X,Y)
//   wait passes N | wait seconds S
//   wait file PATH [S]           (until PATH exists: another program driving the viewer is ready;
//                                 an error after S seconds, default 120)
//   screenshot PATH.png          export PATH.exr          quit
#pragma once
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace fdof::view {

enum class ScriptOp { set, method, open, reference, view, click, wait_passes, wait_seconds, wait_file, screenshot, export_exr, quit };

struct ScriptCommand {
  ScriptOp op = ScriptOp::quit;
  std::string key;     // set: the parameter ("focus", "fstop", ...); view: the view name
  double value = 0.0;  // set: the value; wait passes: N; wait seconds: S; wait file: timeout S
  int x = 0, y = 0;    // click: image pixel (0,0 = top-left)
  std::string path;    // screenshot, export, wait file
  int line = 0;        // 1-based line in the script
};

// One line: a command, nothing (blank or comment), or an error saying why it is bad.
struct ParsedLine {
  std::optional<ScriptCommand> command;
  std::string error;  // non-empty = the line is bad
};
ParsedLine parse_script_line(std::string_view line, int line_number = 0);

// "script FILE:LINE: error: WHY", the one format every script failure is reported in
// ("script FILE: error: WHY" for line 0, the file as a whole).
std::string script_error(const std::string& file, int line, const std::string& why);

struct ScriptError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Every line of `text`; throws ScriptError (script_error format) at the first bad one.
std::vector<ScriptCommand> parse_script(std::string_view text, const std::string& file);
// Reads and parses a file; throws ScriptError if it cannot be read or a line is bad.
std::vector<ScriptCommand> load_script(const std::string& path);

// What the runner needs from the viewer. Each action returns "" on success or why it failed.
class ScriptHost {
 public:
  virtual ~ScriptHost() = default;
  virtual std::string set_parameter(const std::string& key, double value) = 0;
  virtual std::string set_view(const std::string& name) = 0;
  // `method stratified|fourier`.
  virtual std::string set_method(const std::string& name) = 0;
  // `open PATH`: another scene, loaded in the background (a later `wait passes` waits for it).
  virtual std::string open_scene(const std::string& path) = 0;
  // `reference PATH.exr`: the image the render's error is measured against.
  virtual std::string load_reference(const std::string& path) = 0;
  virtual std::string click(int x, int y) = 0;
  // True once the current generation has done `passes` passes or spent its sample budget.
  virtual bool passes_reached(int passes) = 0;
  // Both write in the background (screenshot: the window after this frame is drawn); a later
  // failure is reported by the host as a script_error() at `line`.
  virtual std::string screenshot(const std::string& path, int line) = 0;
  virtual std::string export_exr(const std::string& path, int line) = 0;
  virtual void quit() = 0;
};

class ScriptRunner {
 public:
  ScriptRunner(std::string file, std::vector<ScriptCommand> commands);
  // Runs or checks one command. Returns "" or a script_error() message (the run should stop).
  std::string step(ScriptHost& host, double now_seconds);
  bool done() const { return next_ >= commands_.size(); }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<ScriptCommand> commands_;
  size_t next_ = 0;
  double wait_started_ = -1.0;  // seconds; < 0 = the current wait has not started
};

}  // namespace fdof::view
