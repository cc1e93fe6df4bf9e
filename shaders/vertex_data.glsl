// The attributes each stage hands to the next, written once. Include it after defining
// VERTEX_DATA_BLOCK ("out VertexData" or "in VertexData") and VERTEX_DATA_NAME (the instance, e.g.
// "vertexIn[]"); SHADED comes from the program's defines (flat for flat shading, else smooth).
VERTEX_DATA_BLOCK {
    vec3 worldPosition;
    vec3 normal;
    vec2 st;
    vec2 lightmapSt;
    vec4 bakedColor;
    flat float lightmapLayer;
    flat vec3 heat;
    SHADED vec3 diffuseLight;
    SHADED vec3 specularLight;
} VERTEX_DATA_NAME;
#undef VERTEX_DATA_BLOCK
#undef VERTEX_DATA_NAME
