// Marine snow: the flake texture (snow) across the point sprite (gl_PointCoord, origin upper
// left as in GL 4.3's default), fogged by the flake's distance; the discard test uses its centre.
void main() {
    vec4 c;
    if (!texturedFogged(gl_PointCoord, vCentre, c))
        discard;
    fragColor = c;
}
