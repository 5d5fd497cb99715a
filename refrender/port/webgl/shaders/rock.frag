// Rocks: the three layers are mixed when the texture is built.
void main() {
    writeGBuffer(texture(rockTex, vUV).rgb, 1.0);
}
