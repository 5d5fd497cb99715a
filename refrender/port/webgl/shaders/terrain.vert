// Sand and the sea cube: positions are world space already (GLSL ES 3.00 twin of terrain.vert).
void main() {
    gl_Position = vp * vec4(position, 1.0);
    vPosition = position;
    vNormal = normal;
    vUV = uv;
}
