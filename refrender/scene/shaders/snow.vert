// Marine snow (twin of animated.snow_vertex): a point whose size is the flake's diameter
// seen at its distance (PROGRAM_POINT_SIZE), 1 to 16 pixels.
void main() {
    gl_Position = vp * vec4(position, 1.0);
    gl_PointSize = clamp(pointScale * size / gl_Position.w, 1.0, 16.0);
    vCentre = position;
}
