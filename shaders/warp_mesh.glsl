#version 330 core
// Warp meshes (paper Sec. 4.2): a feature's cell drawn on a grid whose vertices the deformation
// has moved. Each vertex carries where it now lies (target pixels) and where it samples the cell
// (cell pixels); the cell is premultiplied RGBA, sampled bilinearly (premultiplied colours
// interpolate without fringes), and written for glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA). The
// grid covers the cell's whole box, whose border is transparent, so the feature's own anti-aliased
// matte is its edge: no triangle edge shows.
#include "lib/coords.glsl"

#if defined VERTEX_SHADER

uniform vec2 u_resolution;   // target size, pixels
uniform vec2 u_cell_size;    // cell texture size, pixels

in vec2 in_pos;              // where the vertex lies now, target pixels (origin top-left)
in vec2 in_src;              // where it samples the cell, cell pixels

out vec2 v_uv;

void main() {
    v_uv = (in_src + 0.5) / u_cell_size;
    gl_Position = pixel_to_clip(in_pos, u_resolution);
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_cell;

in vec2 v_uv;
out vec4 f_color;

void main() {
    f_color = texture(u_cell, v_uv);
}

#endif
