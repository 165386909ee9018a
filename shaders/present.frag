#version 330 core
// Shows the display texture image.frag filled: no per-frame colour work.
in vec2 v_uv;
out vec4 frag_colour;
uniform sampler2D u_image;

void main() { frag_colour = vec4(texture(u_image, v_uv).rgb, 1.0); }
