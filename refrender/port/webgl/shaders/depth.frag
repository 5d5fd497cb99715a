// The depth read-back (WebGL2 has no glReadPixels of DEPTH_COMPONENT): the face's
// DEPTH_COMPONENT24 texture, texel by texel into a float target, read back as FLOAT.
uniform highp sampler2D depthTex;
layout(location = 0) out vec4 depthValue;
void main() {
    depthValue = vec4(texelFetch(depthTex, ivec2(gl_FragCoord.xy), 0).r, 0.0, 0.0, 0.0);
}
