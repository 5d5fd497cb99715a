// The full-screen quad (twin of final.final_vertex).
void main() {
    gl_Position = vec4(position, 0.0, 1.0);
}
