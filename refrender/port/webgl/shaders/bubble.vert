// Bubbles: the vertex and geometry shaders of the GLSL 4.30 port in one. ES 3.00 has no
// geometry shader, so each point is an instanced TRIANGLE_STRIP of 4 vertices: instance
// gl_InstanceID = g * pointsPerInstance + i is point i of the GS path's instance g (the
// particle rows are repeated once per generator), and gl_VertexID the strip vertex the
// GS emits as its (gl_VertexID + 1)-th: bottom-left, bottom-right, top-left, top-right.
// The same operations as bubble.vert then bubble.geom, in the same order.
uniform int pointsPerInstance;   // the particle rows per generator

void main() {
    vec3 x = generators[gl_InstanceID / pointsPerInstance] + offset;
    vec4 p = view * vec4(x, 1.0);
    float vSize = radius;
    float cx = (gl_VertexID & 1) == 0 ? -1.0 : 1.0;
    float cy = (gl_VertexID & 2) == 0 ? -1.0 : 1.0;
    gl_Position = projection * vec4(p.x + cx * vSize, p.y + cy * vSize, p.z, p.w);
    gUV = vec2((cx + 1.0) * 0.5, (cy + 1.0) * 0.5);
    gCentre = x;
}
