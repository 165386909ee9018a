// False-colour previews of the analysis maps, one PNG per layer with its legend in real units.
#include <iterator>
#include <string>
#include <vector>

#include "app/cli/cli_util.h"
#include "app/cli/commands.h"
#include "core/analysis.h"
#include "core/false_color.h"

namespace fdof::cli {

namespace {

constexpr const char* kLayerNames[] = {"Z", "coc", "bandwidth", "density", "lens_variance", "lens_spp", "occlusion"};

std::string png_path_of(const std::string& exr_path, const char* layer) {
  const size_t dot = exr_path.rfind('.');
  return (dot == std::string::npos ? exr_path : exr_path.substr(0, dot)) + "." + layer + ".png";
}

}  // namespace

std::vector<std::string> analysis_png_paths(const std::string& exr_path) {
  std::vector<std::string> paths;
  for (const char* name : kLayerNames) paths.push_back(png_path_of(exr_path, name));
  return paths;
}

void write_analysis_pngs(const std::string& exr_path, const AnalysisMaps& maps, OutputFiles& outputs) {
  struct Layer {
    const Image* image;
    bool log;
    const char* unit;
    const char* title;
  };
  // In kLayerNames' order.
  const Layer layers[] = {
      {&maps.depth, true, "m", "depth"},
      {&maps.coc, true, "px", "circle of confusion"},
      {&maps.bandwidth, true, "cycles/px", "image bandwidth"},
      {&maps.density, true, "samples/px", "image sample density"},
      {&maps.lens_variance, true, "rel.", "lens variance"},
      {&maps.lens_spp, true, "samples", "lens samples per image sample"},
      {&maps.occlusion, false, "occluders", "occlusion"},
  };
  static_assert(std::size(layers) == std::size(kLayerNames));
  for (size_t i = 0; i < std::size(layers); ++i) {
    const Layer& l = layers[i];
    FalseColorScale scale = auto_scale(*l.image, l.log, l.unit, l.title);
    scale.counts = l.image == &maps.occlusion;
    outputs.write(png_path_of(exr_path, kLayerNames[i]), [&](const std::string& to) { write_false_color_png(to, *l.image, scale); });
  }
}

}  // namespace fdof::cli
