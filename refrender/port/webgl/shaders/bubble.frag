// Bubbles: the discard test and the fog use the centre.
void main() {
    vec4 c;
    if (!texturedFogged(gUV, gCentre, c))
        discard;
    fragColor = c;
}
