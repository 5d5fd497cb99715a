// The occlusion test of the animated objects (twin of animated.occluded).

// True where the static scene in direction x is nearer than the point x itself.
bool occluded(vec3 x) {
    vec4 p = texture(gPosition, x);
    return p.w > 0.0 && dot(p.xyz, p.xyz) < dot(x, x);
}
