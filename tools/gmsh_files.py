"""Writing gmsh's own .msh test files (imported by the tools/gen_test_*.py scripts)."""


def write_with_views(gmsh, path, views, version=4.1, binary=0):
    """Write gmsh's current model to `path` as MSH `version` (ASCII, or binary if `binary`),
    only the elements of physical groups where there are some (Mesh.SaveAll 0), then append
    each of `views` without a second copy of the mesh (PostProcessing.SaveMesh 0, restored to
    gmsh's default 1 after)."""
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    gmsh.option.setNumber("Mesh.Binary", binary)
    gmsh.write(path)
    gmsh.option.setNumber("PostProcessing.SaveMesh", 0)
    for view in views:
        gmsh.view.write(view, path, append=True)
    gmsh.option.setNumber("PostProcessing.SaveMesh", 1)
