// False-colour previews of the analysis maps, one PNG per layer with its legend in real units.
#include <string>

#include "app/cli/cli_util.h"
#include "app/cli/commands.h"
#include "core/analysis.h"
#include "core/false_color.h"

namespace fdof::cli {

void write_analysis_pngs(const std::string& exr_path, const AnalysisMaps& maps, OutputFiles& outputs) {
  const size_t dot = exr_path.rfind('.');
  const std::string stem = dot == std::string::npos ? exr_path : exr_path.substr(0, dot);
  struct Layer {
    const char* name;
    const Image* image;
    bool log;
    const char* unit;
    const char* title;
  };
  const Layer layers[] = {
      {"Z", &maps.depth, true, "m", "depth"},
      {"coc", &maps.coc, false, "px", "circle of confusion"},
      {"bandwidth", &maps.bandwidth, false, "cycles/px", "image bandwidth"},
      {"density", &maps.density, true, "samples/px", "image sample density"},
      {"lens_variance", &maps.lens_variance, true, "rel.", "lens variance"},
      {"lens_spp", &maps.lens_spp, true, "samples", "lens samples per image sample"},
      {"occlusion", &maps.occlusion, false, "occluders", "occlusion"},
  };
  for (const Layer& l : layers) {
    const FalseColorScale scale = auto_scale(*l.image, l.log, l.unit, l.title);
    outputs.write(stem + "." + l.name + ".png", [&](const std::string& to) { write_false_color_png(to, *l.image, scale); });
  }
}

}  // namespace fdof::cli
