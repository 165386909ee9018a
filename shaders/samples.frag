#version 330 core
// A sample's point, coloured by its lens count on the false-colour map (log scale, 1 to max).
in float v_t;
out vec4 frag_colour;
uniform sampler2D u_colormap;

void main() { frag_colour = vec4(texture(u_colormap, vec2(v_t, 0.5)).rgb, 1.0); }
