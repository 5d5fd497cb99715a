// One rock instance (GLSL ES 3.00 twin of rock.vert): its offset and uniform scale come from
// texel (gl_InstanceID, 0) of the RGBA32F offsets texture.
void main() {
    vec4 offset = texelFetch(rockOffsets, ivec2(gl_InstanceID, 0), 0);
    vec3 p = position * offset.w + offset.xyz;
    gl_Position = vp * vec4(p, 1.0);
    vPosition = p;
    vNormal = normal;
    vUV = uv;
}
