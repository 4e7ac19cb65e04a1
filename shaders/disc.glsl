#version 330 core
// Streak discs (paper Sec. 4.1): one instanced quad per disc, an analytic anti-aliased disc,
// written as premultiplied alpha for glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA).
#include "lib/coords.glsl"

// Discs thinner than this are drawn at this radius with alpha scaled by (r / MIN_RADIUS)^2: the
// covered area (and so the ink) stays pi r^2 a while the disc fades out instead of flickering
// between pixel centres.
#ifndef MIN_RADIUS
#define MIN_RADIUS 1.5
#endif

#if defined VERTEX_SHADER

uniform vec2 u_resolution;

in vec2 in_center;   // pixels, origin top-left
in float in_radius;  // pixels
in vec4 in_color;    // straight (non-premultiplied) RGBA in 0..1

out vec2 v_offset;         // pixels from the disc centre
flat out float v_radius;
flat out vec4 v_color;     // premultiplied

const vec2 CORNERS[4] = vec2[4](vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(-1.0, 1.0), vec2(1.0, 1.0));

void main() {
    float radius = max(in_radius, MIN_RADIUS);
    vec4 color = clamp(in_color, 0.0, 1.0);
    float fade = in_radius / radius;
    float alpha = color.a * fade * fade;
    v_color = vec4(color.rgb * alpha, alpha);
    // The linear edge ramp adds pi / 12 px^2 to the disc's area; shrinking the ramp's midpoint
    // radius to sqrt(r^2 - 1/12) (an edge shift of ~1 / (24 r) px) makes the ink exactly pi r^2 a.
    v_radius = sqrt(radius * radius - 1.0 / 12.0);
    // The edge ramp ends at radius + 0.5; the extra half pixel keeps every touched centre inside.
    v_offset = CORNERS[gl_VertexID] * (radius + 1.0);
    gl_Position = pixel_to_clip(in_center + v_offset, u_resolution);
    if (!(in_radius > 0.0) || !(alpha > 0.0)) {
        // Invisible: collapse the quad to a point so it makes no fragments.
        gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
    }
}

#elif defined FRAGMENT_SHADER

in vec2 v_offset;
flat in float v_radius;
flat in vec4 v_color;

out vec4 f_color;

void main() {
    // Coverage falls linearly from 1 to 0 over the pixel straddling the edge: a ~1 px smooth edge.
    float coverage = clamp(v_radius + 0.5 - length(v_offset), 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    f_color = v_color * coverage;
}

#endif
