// Sun rays (twin of animated.ray_vertex).
void main() {
    gl_Position = view * vec4(position, 1.0);
    vVisibility = visibility;
}
