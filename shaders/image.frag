#version 330 core
in vec2 v_uv;
out vec4 frag_colour;

uniform sampler2D u_image;     // float layer: RGB(A) radiance, or a scalar in .r
uniform sampler2D u_colormap;  // 256x1 false-colour table, already display-encoded
uniform int u_mode;            // 0 = colour, 1 = scalar in false colour
uniform float u_exposure;      // linear multiplier, 2^EV
uniform int u_tonemap;         // colour mode: 0 = clamp, 1 = ACES filmic fit
uniform vec2 u_range;          // scalar mode: values mapped to the two ends of the table
uniform int u_log;             // scalar mode: colour by log(value)
uniform float u_no_data;       // scalar mode: values >= this mean "nothing there"

vec3 srgb_encode(vec3 c) {
  vec3 lo = 12.92 * c;
  vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
  return mix(lo, hi, step(vec3(0.0031308), c));
}

// Narkowicz's fit of the ACES film curve: a soft shoulder instead of hard clipping.
vec3 aces_film(vec3 x) {
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
  vec4 t = texture(u_image, v_uv);
  if (u_mode == 0) {
    if (any(isnan(t.rgb))) {  // make bad samples visible instead of black
      frag_colour = vec4(1.0, 0.0, 1.0, 1.0);
      return;
    }
    vec3 c = max(t.rgb, vec3(0.0)) * u_exposure;
    c = u_tonemap == 1 ? aces_film(c) : clamp(c, 0.0, 1.0);
    frag_colour = vec4(srgb_encode(c), 1.0);
    return;
  }
  float v = t.r;
  // Grey: nothing there, or 0 (or less) on a log scale, which has no colour for it.
  if (isnan(v) || v >= u_no_data || (u_log == 1 && v <= 0.0)) {
    frag_colour = vec4(0.25, 0.25, 0.25, 1.0);
    return;
  }
  float x;
  if (u_log == 1) {
    float lo = log(max(u_range.x, 1e-30));
    float hi = log(max(u_range.y, 1e-30));
    x = (log(max(v, 1e-30)) - lo) / max(hi - lo, 1e-12);
  } else {
    x = (v - u_range.x) / max(u_range.y - u_range.x, 1e-30);
  }
  x = clamp(x, 0.0, 1.0);
  // Sample texel centres only, so both ends of the table are reachable.
  frag_colour = vec4(texture(u_colormap, vec2((x * 255.0 + 0.5) / 256.0, 0.5)).rgb, 1.0);
}
