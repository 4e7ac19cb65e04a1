// Pixel coordinates -> clip space, the one place where image and GL orientation meet.
//
// mcflow pixel coordinates are (x, y) with the origin at the top-left of the image and y growing
// downwards; pixel (column j, row i) covers [j - 0.5, j + 0.5] x [i - 0.5, i + 0.5], so its centre
// is at (j, i) as in OpenCV. GL puts window row 0 at the bottom and glReadPixels / texture uploads
// go bottom row first. Mapping image row y to GL window row y (y = 0 -> NDC -1) flips the picture
// here, once: framebuffer memory is then in image order, and neither readback nor texture upload
// needs a flip in numpy.
vec4 pixel_to_clip(vec2 p, vec2 resolution) {
    vec2 ndc = (p + 0.5) / resolution * 2.0 - 1.0;
    return vec4(ndc, 0.0, 1.0);
}
