// The rendering methods, one label table for the command line and the viewer.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace fdof {

enum class Method { stratified, adaptive_lens, blur, fourier };

struct MethodLabel {
  Method method;
  const char* name;         // as typed: --method NAME
  const char* description;  // one line, for --help and tooltips
};

inline const std::vector<MethodLabel>& method_labels() {
  static const std::vector<MethodLabel> labels = {
      {Method::stratified, "stratified", "image and lens stratified, the same samples in every pixel (--spp)"},
      {Method::adaptive_lens, "adaptive-lens",
       "the paper's Sec. 4.3 baseline: a pilot per pixel estimates the lens variance, Eq. 6 allocates the rest (--target-error)"},
      {Method::blur, "blur",
       "the paper's Sec. 4.4 baseline: a pinhole render blurred by each pixel's circle of confusion (--spp); biased"},
      {Method::fourier, "fourier",
       "adaptive: image samples by the analysed bandwidth, lens samples by the analysed variance (--target-error)"},
  };
  return labels;
}

inline std::optional<Method> method_from_name(const std::string& name) {
  for (const MethodLabel& l : method_labels())
    if (name == l.name) return l.method;
  return std::nullopt;
}

inline std::string method_names() {
  std::string out;
  for (const MethodLabel& l : method_labels()) out += (out.empty() ? "" : ", ") + std::string(l.name);
  return out;
}

}  // namespace fdof
