// Bubbles (twin of animated.bubble_vertex): one particle set, instanced per generator.
void main() {
    vec3 x = generators[gl_InstanceID] + offset;
    gl_Position = view * vec4(x, 1.0);
    vSize = radius;
    vCentre = x;
}
