// Marine snow (twin of animated.snow_fragment): the flake texture (snow) across the point sprite
// (gl_PointCoord), fogged by the flake's distance; the discard test uses its centre.
void main() {
    vec4 c;
    if (!texturedFogged(gl_PointCoord, vCentre, c))
        discard;
    fragColor = c;
}
