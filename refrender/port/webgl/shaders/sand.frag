// Sand: the green patches' alpha mixes them over the sand.
void main() {
    vec4 sand = texture(sandTex, vUV);
    vec4 green = texture(greenTex, vUV);
    writeGBuffer(mix(sand, vec4(green.rgb, 1.0), green.a).rgb, 1.0);
}
