// CLAMP_TO_BORDER, which WebGL2 lacks, for LINEAR RGBA8 lookups: GL 4.3 §8.14.2 eq. 8.8-8.9
// with table 8.19's clamp to [-1, size], a texel outside the image reading the border
// colour. The border colour is used as float (clamped to [0, 1]), NOT rounded to 8 bits,
// and mixed with the texels c * (1/255) by nested lerps a + alpha * (b - a), first in s,
// then in t: as refrender's float path (refrender.raster.sampling.float_path) and
// llvmpipe filter a UNORM8 texture with a border.
vec4 borderTexel(highp sampler2D tex, vec4 border, ivec2 ij, ivec2 size) {
    if (ij.x < 0 || ij.y < 0 || ij.x >= size.x || ij.y >= size.y)
        return border;
    return texelFetch(tex, ij, 0);
}

vec4 textureClampToBorder(highp sampler2D tex, vec4 border, vec2 st) {
    ivec2 size = textureSize(tex, 0);
    vec2 u = st * vec2(size) - 0.5;
    vec2 f = floor(u);
    vec2 w = u - f;
    ivec2 i0 = clamp(ivec2(f), ivec2(-1), size);
    ivec2 i1 = clamp(ivec2(f) + 1, ivec2(-1), size);
    vec4 t00 = borderTexel(tex, border, ivec2(i0.x, i0.y), size);
    vec4 t10 = borderTexel(tex, border, ivec2(i1.x, i0.y), size);
    vec4 t01 = borderTexel(tex, border, ivec2(i0.x, i1.y), size);
    vec4 t11 = borderTexel(tex, border, ivec2(i1.x, i1.y), size);
    vec4 a = t00 + w.x * (t10 - t00);
    vec4 b = t01 + w.x * (t11 - t01);
    return a + w.y * (b - a);
}
