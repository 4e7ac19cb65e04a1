"""Shader loader: stage defines, user defines, #include splicing, #line mapping of driver errors."""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np
import pytest

from mcflow.render.programs import MAX_INCLUDE_DEPTH, ShaderError, load_program, program_files, stage_sources

# A full-screen triangle whose fragment colour comes from VALUE (a define) and lib/value.glsl.
VALUE_PROGRAM = """#version 330 core
#include "lib/value.glsl"
#if defined VERTEX_SHADER
const vec2 P[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
void main() { gl_Position = vec4(P[gl_VertexID], 0.0, 1.0); }
#elif defined FRAGMENT_SHADER
out vec4 f_color;
void main() { f_color = vec4(scaled(VALUE), 0.0, 0.0, 1.0); }
#endif
"""
VALUE_LIB = """// helper shared by both stages
float scaled(float x) {
    return x * SCALE;
}
"""


@pytest.fixture
def root(tmp_path) -> Path:
    folder = tmp_path / "shaders"
    (folder / "lib").mkdir(parents=True)
    (folder / "value.glsl").write_text(VALUE_PROGRAM)
    (folder / "lib" / "value.glsl").write_text(VALUE_LIB)
    return folder


def draw_red(ctx, program) -> int:
    """Draw the full-screen triangle into a 2x2 framebuffer; return the red byte."""
    fbo = ctx.simple_framebuffer((2, 2))
    vao = ctx.vertex_array(program, [])
    try:
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        ctx.disable(moderngl.BLEND)
        vao.render(moderngl.TRIANGLES, vertices=3)
        return int(np.frombuffer(fbo.read(components=4), np.uint8)[0])
    finally:
        from mcflow.render.context import unbind_framebuffer

        unbind_framebuffer(ctx)
        vao.release()
        fbo.release()


def test_defines_and_includes_reach_the_shader(ctx, root):
    half = load_program("value", {"VALUE": 0.5, "SCALE": 1.0}, ctx=ctx, root=root)
    quarter = load_program("value", {"VALUE": 0.5, "SCALE": 0.5}, ctx=ctx, root=root)
    assert draw_red(ctx, half) == 128
    assert draw_red(ctx, quarter) == 64
    assert load_program("value", {"SCALE": 1.0, "VALUE": 0.5}, ctx=ctx, root=root) is half  # cached


def test_stage_sources_layout(root):
    src = stage_sources("value", {"VALUE": 1, "SCALE": True, "FLAG": False}, root=root)
    assert sorted(src) == ["FRAGMENT_SHADER", "VERTEX_SHADER"]
    lines = src["VERTEX_SHADER"].splitlines()
    assert lines[:5] == ["#version 330 core", "#define VERTEX_SHADER", "#define FLAG 0", "#define SCALE 1", "#define VALUE 1"]
    assert lines[5] == "#line 2 0"
    assert "float scaled(float x) {" in lines
    assert "#include" not in src["FRAGMENT_SHADER"]


def test_program_files_lists_includes_once(root):
    (root / "lib" / "common.glsl").write_text("const float SCALE = 1.0;\n")
    (root / "lib" / "value.glsl").write_text('#include "lib/common.glsl"\n' + VALUE_LIB.replace("SCALE", "K"))
    (root / "lib" / "k.glsl").write_text('#include "lib/common.glsl"\nconst float K = SCALE;\n')
    (root / "diamond.glsl").write_text(VALUE_PROGRAM.replace('#include "lib/value.glsl"', '#include "lib/k.glsl"\n#include "lib/value.glsl"'))
    files = program_files("diamond", root=root)
    assert [p.relative_to(root).as_posix() for p in files] == ["diamond.glsl", "lib/k.glsl", "lib/common.glsl", "lib/value.glsl"]
    assert all(p.is_absolute() for p in files)


def test_diamond_include_compiles_once(ctx, root):
    test_program_files_lists_includes_once(root)
    assert draw_red(ctx, load_program("diamond", {"VALUE": 1.0}, ctx=ctx, root=root)) == 255


def test_shipped_disc_program_files():
    names = [p.name for p in program_files("disc")]
    assert names == ["disc.glsl", "coords.glsl"]


def test_error_in_included_file_names_that_file_and_line(ctx, root):
    (root / "lib" / "value.glsl").write_text(VALUE_LIB.replace("return x * SCALE;", "return x * undefined_thing;"))
    with pytest.raises(ShaderError) as err:
        load_program("value", {"VALUE": 1.0, "SCALE": 1.0}, ctx=ctx, root=root)
    assert err.value.locations[0] == ("shaders/lib/value.glsl", 3)
    assert "shaders/lib/value.glsl:3: error:" in str(err.value)
    assert "undefined_thing" in str(err.value)


def test_error_after_an_include_maps_to_the_program_file(ctx, root):
    broken = VALUE_PROGRAM.replace("f_color = vec4(scaled(VALUE), 0.0, 0.0, 1.0);", "f_color = vec4(scaled(VALUE), 0.0, 0.0, 1.0)")
    (root / "value.glsl").write_text(broken)
    with pytest.raises(ShaderError) as err:
        load_program("value", {"VALUE": 1.0, "SCALE": 1.0}, ctx=ctx, root=root)
    # Line 8 is the fragment main(); the driver sees the error at the closing brace on line 8.
    assert err.value.locations[0] == ("shaders/value.glsl", 8)
    assert str(err.value).splitlines()[1].startswith("shaders/value.glsl:8: error: syntax error")
    assert "(fragment shader)" in str(err.value)


def test_missing_define_is_a_compile_error(ctx, root):
    with pytest.raises(ShaderError, match=r"shaders/value.glsl:8: .*VALUE"):
        load_program("value", {"SCALE": 1.0}, ctx=ctx, root=root)


def test_link_errors_are_reported(ctx, root):
    (root / "link.glsl").write_text(
        "#version 330 core\n#if defined VERTEX_SHADER\nout vec2 v_a;\n"
        "void main() { v_a = vec2(1.0); gl_Position = vec4(0.0); }\n"
        "#elif defined FRAGMENT_SHADER\nin vec3 v_a;\nout vec4 f;\nvoid main() { f = vec4(v_a, 1.0); }\n#endif\n"
    )
    with pytest.raises(ShaderError, match=r"v_a.*\(link\)"):
        load_program("link", ctx=ctx, root=root)


def test_geometry_stage_is_built_when_present(ctx, root):
    (root / "geo.glsl").write_text(
        "#version 330 core\n#if defined VERTEX_SHADER\nvoid main() { gl_Position = vec4(0.0, 0.0, 0.0, 1.0); }\n"
        "#elif defined GEOMETRY_SHADER\nlayout(points) in;\nlayout(triangle_strip, max_vertices = 3) out;\n"
        "void main() {\n  gl_Position = vec4(-1.0, -1.0, 0.0, 1.0); EmitVertex();\n"
        "  gl_Position = vec4(3.0, -1.0, 0.0, 1.0); EmitVertex();\n"
        "  gl_Position = vec4(-1.0, 3.0, 0.0, 1.0); EmitVertex();\n  EndPrimitive();\n}\n"
        "#elif defined FRAGMENT_SHADER\nout vec4 f;\nvoid main() { f = vec4(0.2, 0.0, 0.0, 1.0); }\n#endif\n"
    )
    assert sorted(stage_sources("geo", root=root)) == ["FRAGMENT_SHADER", "GEOMETRY_SHADER", "VERTEX_SHADER"]
    program = load_program("geo", ctx=ctx, root=root)
    fbo = ctx.simple_framebuffer((2, 2))
    vao = ctx.vertex_array(program, [])
    fbo.use()
    fbo.clear()
    vao.render(moderngl.POINTS, vertices=1)
    assert np.frombuffer(fbo.read(components=4), np.uint8)[0] == 51
    from mcflow.render.context import unbind_framebuffer

    unbind_framebuffer(ctx)
    vao.release()
    fbo.release()


def test_edited_file_is_recompiled(ctx, root):
    first = load_program("value", {"VALUE": 1.0, "SCALE": 1.0}, ctx=ctx, root=root)
    (root / "lib" / "value.glsl").write_text(VALUE_LIB.replace("x * SCALE", "x * SCALE * 0.25"))
    second = load_program("value", {"VALUE": 1.0, "SCALE": 1.0}, ctx=ctx, root=root)
    assert second is not first
    assert draw_red(ctx, second) == 64


@pytest.mark.parametrize(
    "files, match",
    [
        ({"p.glsl": '#version 330 core\n#include "lib/nope.glsl"\n'}, r"shaders/p.glsl:2: include file 'lib/nope.glsl' not found"),
        ({"p.glsl": '#version 330 core\n#include "../outside.glsl"\n'}, r"outside the shader folder"),
        ({"p.glsl": "void main() {}\n"}, r"shaders/p.glsl:1: the first line must be '#version 330 core'"),
        ({"p.glsl": '#version 330 core\n#include <lib/a.glsl>\n'}, r"shaders/p.glsl:2: malformed include"),
        (
            {"p.glsl": '#version 330 core\n#include "a.glsl"\n', "a.glsl": '\n#include "b.glsl"\n', "b.glsl": '#include "a.glsl"\n'},
            r"shaders/b.glsl:1: include cycle: shaders/a.glsl -> shaders/b.glsl -> shaders/a.glsl",
        ),
        ({"p.glsl": '#version 330 core\n#include "a.glsl"\n', "a.glsl": "#version 330 core\n"}, r"shaders/a.glsl:1: '#version' is allowed only"),
    ],
)
def test_bad_sources_are_reported_with_file_and_line(tmp_path, files, match):
    root = tmp_path / "shaders"
    root.mkdir()
    (tmp_path / "outside.glsl").write_text("float x;\n")
    for name, text in files.items():
        (root / name).write_text(text)
    with pytest.raises(ShaderError, match=match):
        stage_sources("p", root=root)


def test_include_depth_is_limited(tmp_path):
    root = tmp_path / "shaders"
    root.mkdir()
    (root / "p.glsl").write_text('#version 330 core\n#include "f0.glsl"\n')
    for i in range(MAX_INCLUDE_DEPTH + 2):
        (root / f"f{i}.glsl").write_text(f'#include "f{i + 1}.glsl"\n')
    (root / f"f{MAX_INCLUDE_DEPTH + 2}.glsl").write_text("float deep;\n")
    with pytest.raises(ShaderError, match=f"nested deeper than {MAX_INCLUDE_DEPTH}"):
        program_files("p", root=root)
    # Exactly at the limit is fine.
    (root / f"f{MAX_INCLUDE_DEPTH - 1}.glsl").write_text("float deep;\n")
    assert len(program_files("p", root=root)) == MAX_INCLUDE_DEPTH + 1


def test_missing_program_and_bad_defines(root):
    with pytest.raises(ShaderError, match="not found"):
        stage_sources("nothing_here", root=root)
    with pytest.raises(ShaderError, match="bad shader define name"):
        stage_sources("value", {"2BAD": 1}, root=root)
    with pytest.raises(ShaderError, match="bad shader define name"):
        stage_sources("value", {"VERTEX_SHADER": 1}, root=root)
    with pytest.raises(ShaderError, match="must be bool, int, float or str"):
        stage_sources("value", {"X": [1, 2]}, root=root)
    assert "#define X 2.0" in stage_sources("value", {"X": 2.0}, root=root)["VERTEX_SHADER"]


def test_the_shader_files_are_listed_without_numpy_or_a_gl_library():
    """Planning a run hashes each GL op's shader files; a rerun with everything cached should not pay
    for importing numpy or moderngl to do it."""
    import subprocess
    import sys

    code = ("import sys; from mcflow.render.programs import program_files; "
            "names = [p.name for p in program_files('disc')]; "
            "print(names[0], 'numpy' in sys.modules, 'moderngl' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["disc.glsl", "False", "False"]
