textures/x/nan
{
	q3map_surfacelight nan
	q3map_sun inf 1 1 nan 0 0
	q3map_backsplash inf 1e39
}
