// fdof-view: the interactive viewer. Arguments, the window and the frame loop; the viewer's
// logic is in viewer_app.cpp, the worker in render_session.cpp.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/viewer/gl_functions.h"
#include "app/viewer/viewer_app.h"
#include "core/memory.h"

namespace fdof::view {
namespace {

constexpr int kWindowWidth = 1280, kWindowHeight = 720;  // window pixels
constexpr double kFramePeriod = 1.0 / 60.0;               // seconds
// Without input or news, frames stop after kInputLinger and come back every kIdleRefresh
// (so the status clock moves): an idle viewer leaves the CPU to the render.
constexpr double kInputLinger = 0.3, kIdleRefresh = 0.5;   // seconds

const char* kUsage =
    "usage: fdof-view [SCENE] [--width W] [--height H] [--script FILE] [--frame-log FILE]\n"
    "  SCENE            .gltf, .glb or .obj (default: assets/scenes/default/default.gltf)\n"
    "  --width, --height  render size in pixels (default 640 wide, height from the camera, else 480)\n"
    "  --script FILE    replay viewer commands, one per line ('#' starts a comment):\n"
    "                     set focus|fstop|aperture|blades|rotation|bounces|spp|seed|exposure|target-error|\n"
    "                         max-image-spp|max-lens-spp|overlay|refinement V\n"
    "                     method stratified|fourier    view NAME (beauty, depth, coc, bandwidth, density, lens,\n"
    "                         variance, occlusion, samples, rays, difference, relerror)\n"
    "                     click X Y    open PATH    reference PATH.exr    screenshot PATH.png    export PATH.exr\n"
    "                     wait passes N    wait seconds S    wait file PATH [S]    quit\n"
    "  --frame-log FILE on exit, write each UI frame's duration in seconds, one per line\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int parse_size(const std::string& flag, const std::string& value) {
  char* end = nullptr;
  const long v = std::strtol(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || v < 1 || v > 16384)
    throw UsageError(flag + ": '" + value + "' must be a whole number of pixels from 1 to 16384");
  return int(v);
}

// Returns false for --help.
bool parse_args(int argc, char** argv, ViewerOptions& o) {
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i], value;
    if (arg == "--help" || arg == "-h") return false;
    const size_t eq = arg.find('=');
    const bool is_flag = arg.rfind("--", 0) == 0;
    if (is_flag && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
    } else if (is_flag) {
      if (i + 1 >= argc) throw UsageError(arg + ": needs a value");
      value = argv[++i];
    }
    if (!is_flag) positional.push_back(arg);
    else if (arg == "--width") o.width = parse_size(arg, value);
    else if (arg == "--height") o.height = parse_size(arg, value);
    else if (arg == "--script") o.script = value;
    else if (arg == "--frame-log") o.frame_log = value;
    else throw UsageError(arg + ": unknown flag");
  }
  if (positional.size() > 1) throw UsageError("'" + positional[1] + "': only one SCENE may be given");
  o.scene = positional.empty()
                ? (std::filesystem::path(FDOF_SHADER_DIR).parent_path() / "assets/scenes/default/default.gltf").string()
                : positional[0];
  return true;
}

std::string g_glfw_error = "unknown reason";
void on_glfw_error(int code, const char* description) {
  g_glfw_error = std::string(description ? description : "") + " (GLFW error " + std::to_string(code) + ")";
}

// Ctrl+C or a kill: close like the window's close button (the worker is joined, the frame
// log written).
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// When the last input arrived (glfwGetTime seconds): frames are drawn for a while after it.
double g_last_input = 0.0;
void note_input(GLFWwindow*) { g_last_input = glfwGetTime(); }

// The last file dropped on the window, and the keys pressed, taken by the frame loop (GLFW calls
// back on the UI thread).
std::string g_dropped;
std::vector<std::pair<int, bool>> g_key_presses;  // (key, Ctrl held)
// Installed before ImGui's backend, which chains to them.
void install_input_callbacks(GLFWwindow* w) {
  glfwSetCursorPosCallback(w, [](GLFWwindow* x, double, double) { note_input(x); });
  glfwSetMouseButtonCallback(w, [](GLFWwindow* x, int, int, int) { note_input(x); });
  glfwSetScrollCallback(w, [](GLFWwindow* x, double, double) { note_input(x); });
  glfwSetKeyCallback(w, [](GLFWwindow* x, int key, int, int action, int mods) {
    if (action == GLFW_PRESS) g_key_presses.push_back({key, (mods & GLFW_MOD_CONTROL) != 0});
    note_input(x);
  });
  glfwSetCharCallback(w, [](GLFWwindow* x, unsigned) { note_input(x); });
  glfwSetCursorEnterCallback(w, [](GLFWwindow* x, int) { note_input(x); });
  glfwSetWindowFocusCallback(w, [](GLFWwindow* x, int) { note_input(x); });
  glfwSetWindowSizeCallback(w, [](GLFWwindow* x, int, int) { note_input(x); });
  glfwSetWindowRefreshCallback(w, [](GLFWwindow* x) { note_input(x); });
  glfwSetDropCallback(w, [](GLFWwindow* x, int count, const char** paths) {
    if (count > 0) g_dropped = paths[count - 1];
    note_input(x);
  });
}

double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void report_frames(const ViewerOptions& o, std::vector<double> frames) {
  if (!o.frame_log.empty()) {
    std::ofstream out(o.frame_log);
    for (double f : frames) out << f << "\n";
    if (!out) std::fprintf(stderr, "fdof-view: cannot write the frame log %s\n", o.frame_log.c_str());
  }
  if (o.script.empty() || frames.empty()) return;
  std::sort(frames.begin(), frames.end());
  std::fprintf(stderr, "fdof-view: %zu frames, max frame time %.1f ms, median %.1f ms\n", frames.size(),
               1000.0 * frames.back(), 1000.0 * frames[frames.size() / 2]);
}

int run(int argc, char** argv) {
  ViewerOptions options;
  try {
    if (!parse_args(argc, argv, options)) {
      std::printf("%s", kUsage);
      return 0;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "fdof-view: error: %s\n%s", e.what(), kUsage);
    return 2;
  }
  std::optional<ScriptRunner> script;
  if (!options.script.empty()) {
    try {
      script.emplace(options.script, load_script(options.script));
    } catch (const ScriptError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) {
    std::fprintf(stderr, "fdof-view: no display available (%s)\n", g_glfw_error.c_str());
    return 3;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  const std::string title = "fdof-view - " + options.scene;
  GLFWwindow* window = glfwCreateWindow(kWindowWidth, kWindowHeight, title.c_str(), nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "fdof-view: no display available (%s)\n", g_glfw_error.c_str());
    glfwTerminate();
    return 3;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);
  const std::string missing = load_gl_functions(glfwGetProcAddress);
  if (!missing.empty()) {
    std::fprintf(stderr, "fdof-view: OpenGL 3.3 functions missing: %s\n", missing.c_str());
    glfwDestroyWindow(window);
    glfwTerminate();
    return 1;
  }

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // the panel layout is fixed; do not litter the cwd
  ImGui::StyleColorsDark();
  install_input_callbacks(window);
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330");

  int exit_code = 0;
  std::vector<double> frames;
  try {
    ViewerApp app(options, std::move(script), FDOF_SHADER_DIR);
    {
      int ww, wh;
      glfwGetWindowSize(window, &ww, &wh);
      app.warm_up(ww, wh);
      gl.Clear(GL_COLOR_BUFFER_BIT);
      glfwSwapBuffers(window);
    }
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    auto frame_start = start - std::chrono::seconds(1);
    std::string titled_scene = options.scene;
    while (!glfwWindowShouldClose(window) && !app.exit_code() && !g_stop) {
      const double since_frame = seconds_between(frame_start, Clock::now());
      if (since_frame < kFramePeriod) {  // pace to 60 frames per second; input still gets handled
        glfwWaitEventsTimeout(kFramePeriod - since_frame);
        continue;
      }
      if (!app.wants_frame() && glfwGetTime() - g_last_input > kInputLinger && since_frame < kIdleRefresh) {
        glfwWaitEventsTimeout(0.05);
        continue;
      }
      frame_start = Clock::now();
      glfwPollEvents();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      int ww, wh, fw, fh;
      glfwGetWindowSize(window, &ww, &wh);
      glfwGetFramebufferSize(window, &fw, &fh);
      if (!g_dropped.empty()) {
        if (const std::string error = app.open_scene(g_dropped); !error.empty()) std::fprintf(stderr, "fdof-view: %s\n", error.c_str());
        g_dropped.clear();
      }
      for (const auto& [key, ctrl] : g_key_presses) app.key_pressed(key, ctrl);
      g_key_presses.clear();
      app.update(seconds_between(start, frame_start), ww, wh);
      if (app.scene_path() != titled_scene) {  // a scene opened since
        titled_scene = app.scene_path();
        glfwSetWindowTitle(window, ("fdof-view - " + titled_scene).c_str());
      }
      ImGui::Render();
      gl.Viewport(0, 0, fw, fh);
      gl.ClearColor(0.10f, 0.10f, 0.11f, 1.0f);
      gl.Clear(GL_COLOR_BUFFER_BIT);
      app.draw(ww, wh);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      app.after_draw(fw, fh);
      glfwSwapBuffers(window);
      frames.push_back(seconds_between(frame_start, Clock::now()));
    }
    exit_code = app.finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fdof-view: error: %s\n", e.what());
    exit_code = 1;
  }
  report_frames(options, frames);
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}

}  // namespace
}  // namespace fdof::view

int main(int argc, char** argv) {
  fdof::use_transparent_huge_pages(argv);
  fdof::keep_freed_memory_for_reuse();
  return fdof::view::run(argc, argv);
}
