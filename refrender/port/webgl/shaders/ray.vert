// Sun rays: the vertex and geometry shaders of the GLSL 4.30 port in one (see bubble.vert):
// instance gl_InstanceID is ray gl_InstanceID, gl_VertexID the strip vertex. A quad
// pointing away from the sun: the far end d = P - light first (vertices 0, 1), then the
// surface end P (2, 3); +k before -k at each end.
void main() {
    vec4 p = view * vec4(position, 1.0);
    vec4 d = p - light;
    vec2 k = vec2(-1.0, 1.0) * normalize(d).yx;
    int along = gl_VertexID >> 1;
    vec4 b = along == 0 ? d : p;
    float side = (gl_VertexID & 1) == 0 ? 1.0 : -1.0;
    vec2 e = vec2(b.x + side * k.x, b.y + side * k.y);
    gl_Position = projection * vec4(e, b.z, b.w);
    gUV = vec2((1.0 - side) * 0.5, float(along));
    gVisibility = visibility;
    gEye = vec3(e.x / b.w, e.y / b.w, b.z / b.w);
}
