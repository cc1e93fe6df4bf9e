// seed
textures/seed/light
{
	qer_editorimage textures/seed/light.tga
	q3map_lightimage textures/seed/light_blend.tga
	q3map_surfacelight 1000
	q3map_lightRGB 1 0.5 0.25
	q3map_sunExt 1 1 1 140 45 60 2 16
	q3map_sun 1 0.9 0.8 100 220 50
	q3map_skylight 100 3
	q3map_backsplash 50 16
	q3map_lightsubdivide 64
	q3map_lightmapSampleSize 8
	q3map_bounceScale 0.5
	q3map_shadeAngle 120
	q3map_vertexScale 2
	q3map_lightmapBrightness 1.5
	q3map_noVertexShadows
	q3map_noDirty
	surfaceparm nomarks
	/* block
	   comment */
	{
		map $lightmap
		rgbGen identity
	}
	{
		animMap 10 textures/seed/a.tga textures/seed/b.tga
		blendFunc GL_DST_COLOR GL_ZERO
	}
}
textures/seed/sky{surfaceparm sky
	{clampmap "textures/seed/sky.jpg"}}
