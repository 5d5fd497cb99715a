// Seaweed: the top vertices sway in the xz plane.
void main() {
    vec3 p = vec3(position.x + top * sway.x, position.y, position.z + top * sway.y);
    gl_Position = vp * vec4(p, 1.0);
    vPosition = p;
    vUV = uv;
}
