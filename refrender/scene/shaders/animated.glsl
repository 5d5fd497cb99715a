// A helper of the animated objects textured by a 2D texture (twin of animated._textured_fogged);
// occlusion.glsl comes first.

// The object's texel at uv, fogged by the distance of x; false = discard (transparent
// texel, or x behind the static scene).
bool texturedFogged(vec2 uv, vec3 x, out vec4 colour) {
    vec4 c = texture(objectTex, uv);
    if (c.a == 0.0 || occluded(x))
        return false;
    colour = vec4(fog(c.rgb, length(x), fogDistance), c.a);
    return true;
}
