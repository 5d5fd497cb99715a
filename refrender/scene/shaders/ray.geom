// Sun rays (twin of animated.ray_geometry): a quad pointing away from the sun. The far end
// d = P - light first, then the surface end P; +k before -k at each end.
void main() {
    vec4 p = gl_in[0].gl_Position;
    vec4 d = p - light;
    vec2 k = vec2(-1.0, 1.0) * normalize(d).yx;
    for (int along = 0; along < 2; along++) {
        vec4 b = along == 0 ? d : p;
        for (int i = 0; i < 2; i++) {
            float side = i == 0 ? 1.0 : -1.0;
            vec2 e = vec2(b.x + side * k.x, b.y + side * k.y);
            gl_Position = projection * vec4(e, b.z, b.w);
            gUV = vec2((1.0 - side) * 0.5, float(along));
            gVisibility = vVisibility[0];
            gEye = vec3(e.x / b.w, e.y / b.w, b.z / b.w);
            EmitVertex();
        }
    }
    EndPrimitive();
}
