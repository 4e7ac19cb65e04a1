#version 330 core
// Ghost lines (paper Sec. 4.1): wide anti-aliased polylines with per-vertex colour and width,
// written as premultiplied alpha for glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA).
//
// One instanced quad per segment p0 -> p1, covering its capsule plus the anti-aliasing margin. A
// pixel's "field" for a segment is w(s) / 2 - dist, with s the projection parameter on the segment
// and w(s) the interpolated width; coverage is clamp(field + 0.5, 0, 1), a 1 px linear edge ramp.
// Where neighbouring segments overlap (joints), a pixel belongs to the segment with the larger
// field (ties to the earlier one), so every pixel of a polyline is blended once and its coverage is
// that of the whole polyline's distance field: round joins and caps, no darker dots at joints, and
// no special case for sharp turns. The two instances at a joint decide with one function on the
// same floats (flat inputs, the exact pixel centre), so exactly one of them keeps a pixel.
#include "lib/coords.glsl"

// Lines thinner than this are drawn at this width with alpha scaled by w / MIN_WIDTH: the ink per
// unit length stays w a while the line thins out, instead of breaking up between pixel centres.
#ifndef MIN_WIDTH
#define MIN_WIDTH 1.0
#endif

float drawn_width(float w) {
    return max(w, MIN_WIDTH);
}

// Field of segment a -> b (widths wa, wb) at pixel p, and the projection parameter s in [0, 1].
float field(vec2 p, vec2 a, vec2 b, float wa, float wb, out float s) {
    vec2 d = p - a;
    vec2 ab = b - a;
    float len2 = dot(ab, ab);
    // A one-vertex polyline is a segment with a == b: a round dot.
    s = len2 > 0.0 ? clamp(dot(d, ab) / len2, 0.0, 1.0) : 0.0;
    return 0.5 * drawn_width(mix(wa, wb, s)) - length(d - s * ab);
}

// Whether pixel p belongs to segment a -> b rather than to the next one, b -> c (ties to a -> b).
// Widths w are at a, b, c.
bool earlier_owns(vec2 p, vec2 a, vec2 b, vec2 c, vec3 w) {
    float s;
    return field(p, a, b, w.x, w.y, s) >= field(p, b, c, w.y, w.z, s);
}

#if defined VERTEX_SHADER

uniform vec2 u_resolution;

// Pixels, origin top-left. in_prev == in_p0 (in_next == in_p1) means no neighbour there: the CPU
// drops zero-length segments, so a real neighbour's far end never equals the shared vertex.
in vec2 in_prev;
in vec2 in_p0;
in vec2 in_p1;
in vec2 in_next;
in vec4 in_color0;   // straight RGBA in 0..1 at p0
in vec4 in_color1;   // at p1
in vec4 in_widths;   // full stroke widths in pixels at prev, p0, p1, next

flat out vec2 v_prev;
flat out vec2 v_p0;
flat out vec2 v_p1;
flat out vec2 v_next;
flat out vec4 v_color0;  // premultiplied (colour interpolates premultiplied: no fringe of an
                         // invisible vertex's colour)
flat out vec4 v_color1;
flat out vec4 v_widths;

const vec2 CORNERS[4] = vec2[4](vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(-1.0, 1.0), vec2(1.0, 1.0));

vec4 premultiplied(vec4 color) {
    color = clamp(color, 0.0, 1.0);
    return vec4(color.rgb * color.a, color.a);
}

void main() {
    v_prev = in_prev;
    v_p0 = in_p0;
    v_p1 = in_p1;
    v_next = in_next;
    v_widths = in_widths;
    v_color0 = premultiplied(in_color0);
    v_color1 = premultiplied(in_color1);

    vec2 ab = in_p1 - in_p0;
    float len = length(ab);
    vec2 along = len > 0.0 ? ab / len : vec2(1.0, 0.0);
    vec2 across = vec2(-along.y, along.x);
    // The edge ramp ends half a pixel past the stroke; one more half pixel keeps every touched
    // pixel centre strictly inside the quad.
    float half_extent = 0.5 * max(drawn_width(in_widths.y), drawn_width(in_widths.z)) + 1.0;
    vec2 corner = CORNERS[gl_VertexID];
    vec2 base = corner.x < 0.0 ? in_p0 - along * half_extent : in_p1 + along * half_extent;
    gl_Position = pixel_to_clip(base + across * (corner.y * half_extent), u_resolution);
    if (!(max(in_widths.y, in_widths.z) > 0.0) || !(max(v_color0.a, v_color1.a) > 0.0)) {
        // Invisible: collapse the quad to a point so it makes no fragments.
        gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
    }
}

#elif defined FRAGMENT_SHADER

flat in vec2 v_prev;
flat in vec2 v_p0;
flat in vec2 v_p1;
flat in vec2 v_next;
flat in vec4 v_color0;
flat in vec4 v_color1;
flat in vec4 v_widths;

out vec4 f_color;

void main() {
    // The pixel centre, exactly: an interpolated position could differ between two instances.
    vec2 p = gl_FragCoord.xy - 0.5;
    float s;
    float own = field(p, v_p0, v_p1, v_widths.y, v_widths.z, s);
    float coverage = clamp(own + 0.5, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    // Both instances at a joint ask the same question with the same arguments in the same roles.
    if (any(notEqual(v_prev, v_p0)) && earlier_owns(p, v_prev, v_p0, v_p1, v_widths.xyz)) {
        discard;
    }
    if (any(notEqual(v_next, v_p1)) && !earlier_owns(p, v_p0, v_p1, v_next, v_widths.yzw)) {
        discard;
    }
    float fade = clamp(mix(v_widths.y, v_widths.z, s), 0.0, MIN_WIDTH) / MIN_WIDTH;
    f_color = mix(v_color0, v_color1, s) * (coverage * fade);
}

#endif
