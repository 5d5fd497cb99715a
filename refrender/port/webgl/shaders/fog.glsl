// Linear distance fog, shared by the final and the animated passes.
vec3 fog(vec3 colour, float distance, float fogDistance) {
    return mix(colour, seaColor, clamp(distance / fogDistance, 0.0, 1.0));
}
