#version 330 core
// One point per image sample: a_sample = (x, y) in image pixels and the sample's lens count.
// u_viewport = (offset.x, offset.y, zoom, 0) maps image pixels to window pixels;
// u_window = window size in pixels.
layout(location = 0) in vec3 a_sample;
uniform vec4 u_viewport;
uniform vec2 u_window;
uniform float u_log_max_lens;  // log of the largest lens count, for the colour scale
uniform float u_point_size;
out float v_t;

void main() {
  vec2 window = u_viewport.xy + a_sample.xy * u_viewport.z;
  vec2 ndc = vec2(2.0 * window.x / u_window.x - 1.0, 1.0 - 2.0 * window.y / u_window.y);
  gl_Position = vec4(ndc, 0.0, 1.0);
  gl_PointSize = u_point_size;
  v_t = u_log_max_lens > 0.0 ? clamp(log(max(a_sample.z, 1.0)) / u_log_max_lens, 0.0, 1.0) : 0.0;
}
