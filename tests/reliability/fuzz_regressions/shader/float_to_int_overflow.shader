textures/x/sun
{
	q3map_sunExt 1 1 1 100 0 45 2 1e30
	q3map_skylight 100 -1e30
	q3map_lightmapSampleSize 3e9
}
