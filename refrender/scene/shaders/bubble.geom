// Bubbles (twin of animated.bubble_geometry): a camera-facing quad of half-size vSize,
// corners bottom-left, bottom-right, top-left, top-right.
void main() {
    for (int j = 0; j < 2; j++) {
        for (int i = 0; i < 2; i++) {
            float cx = i == 0 ? -1.0 : 1.0;
            float cy = j == 0 ? -1.0 : 1.0;
            vec4 p = gl_in[0].gl_Position;
            gl_Position = projection * vec4(p.x + cx * vSize[0], p.y + cy * vSize[0], p.z, p.w);
            gUV = vec2((cx + 1.0) * 0.5, (cy + 1.0) * 0.5);
            gCentre = vCentre[0];
            EmitVertex();
        }
    }
    EndPrimitive();
}
