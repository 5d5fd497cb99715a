// Seaweed.
void main() {
    vec4 c;
    if (!texturedFogged(vUV, vPosition, c))
        discard;
    fragColor = c;
}
