// Marine snow: a point whose size is the flake's diameter seen at its distance, 1 to 16
// pixels. ES 3.00 always takes gl_PointSize from the vertex shader (GL 4.3 needs
// PROGRAM_POINT_SIZE enabled: the draw row's state says so).
void main() {
    gl_Position = vp * vec4(position, 1.0);
    gl_PointSize = clamp(pointScale * size / gl_Position.w, 1.0, 16.0);
    vCentre = position;
}
