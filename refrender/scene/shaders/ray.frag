// Sun rays (twin of animated.ray_fragment): no fog; alpha scaled by the ray's visibility.
void main() {
    vec4 c = texture(objectTex, gUV);
    float a = c.a * gVisibility;
    if (a == 0.0)
        discard;
    vec3 x = (mv * vec4(gEye, 0.0)).xyz;    // eye to world (a rotation)
    if (occluded(x))
        discard;
    fragColor = vec4(c.rgb, a);
}
