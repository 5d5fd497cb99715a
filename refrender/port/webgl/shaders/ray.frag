// Sun rays: no fog; alpha scaled by the ray's visibility. The ray texture is CLAMP_TO_BORDER
// (border.glsl: objectTexBorder is the bundle's border colour, set from JavaScript).
uniform vec4 objectTexBorder;   // the ray texture's border colour (border.glsl)

void main() {
    vec4 c = textureClampToBorder(objectTex, objectTexBorder, gUV);
    float a = c.a * gVisibility;
    if (a == 0.0)
        discard;
    vec3 x = (mv * vec4(gEye, 0.0)).xyz;    // eye to world (a rotation)
    if (occluded(x))
        discard;
    fragColor = vec4(c.rgb, a);
}
