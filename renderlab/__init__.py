"""renderlab: the classic visible-surface, illumination and shading algorithms, measured."""
