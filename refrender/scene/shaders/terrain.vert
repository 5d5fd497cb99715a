// Sand and the sea cube: positions are world space already (twin of static.terrain_vertex).
void main() {
    gl_Position = vp * vec4(position, 1.0);
    vPosition = position;
    vNormal = normal;
    vUV = uv;
}
