// Helpers of the animated objects.

// True where the static scene in direction x is nearer than the point x itself.
bool occluded(vec3 x) {
    vec4 p = texture(gPosition, x);
    return p.w > 0.0 && dot(p.xyz, p.xyz) < dot(x, x);
}

// The object's texel at uv, fogged by the distance of x; false = discard (transparent
// texel, or x behind the static scene).
bool texturedFogged(vec2 uv, vec3 x, out vec4 colour) {
    vec4 c = texture(objectTex, uv);
    if (c.a == 0.0 || occluded(x))
        return false;
    colour = vec4(fog(c.rgb, length(x), fogDistance), c.a);
    return true;
}
