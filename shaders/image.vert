#version 330 core
// A textured quad from gl_VertexID alone (no vertex buffer): u_rect = (x0, y0, x1, y1) in
// normalised device coordinates, (x0, y0) the corner where the image's top-left pixel goes.
uniform vec4 u_rect;
out vec2 v_uv;  // (0,0) = top-left of the image (texture row 0 is image row 0)

void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  v_uv = corner;
  gl_Position = vec4(mix(u_rect.xy, u_rect.zw, corner), 0.0, 1.0);
}
