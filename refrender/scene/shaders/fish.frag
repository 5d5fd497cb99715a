// Fish (twin of animated.fish_fragment): the fin pose is the texture array's layer; the
// discard test and the fog use the fish's centre.
void main() {
    vec4 c = texture(objectTex, vec3(vUV, vPose));
    if (c.a == 0.0 || occluded(vCentre))
        discard;
    fragColor = vec4(fog(c.rgb, length(vCentre), fogDistance), c.a);
}
