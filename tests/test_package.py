"""The package as installed: public names resolve, the core stays light, plugins are lazy."""
import subprocess
import sys

import pytest

import fapstream
from fapstream.consumer import CONSUMERS, Consumer, get_consumer

HEAVY = ("pyrender", "pxr", "sklearn", "scipy", "matplotlib", "skimage", "trimesh", "OpenGL", "PIL")


@pytest.mark.parametrize("name", [n for n in fapstream.__all__ if n != "__version__"])
def test_every_public_name_resolves(name):
    assert getattr(fapstream, name) is not None


def _imported_after(code: str) -> list[str]:
    probe = f"import sys\n{code}\nprint(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return [m for m in out.stdout.strip().split(",") if m]


def test_import_fapstream_needs_only_the_core():
    assert _imported_after("import fapstream, fapstream.wire, fapstream.transport, fapstream.log") == []


def test_streaming_a_synthesized_text_needs_only_the_core():
    code = ("import fapstream\n"
            "msgs = list(fapstream.synthesize('Dobrý den', lang='cs').messages())\n"
            "from fapstream.wire import End, Hello\n"
            "assert isinstance(msgs[0], Hello) and isinstance(msgs[-1], End)")
    assert _imported_after(code) == []


def test_builtin_consumers_are_registered_and_load_lazily():
    assert {"spline_rig", "usd", "cartoon", "fapfile"} <= set(CONSUMERS.names())
    for name in CONSUMERS.names():
        cls = CONSUMERS.load(name)
        for method in ("open", "apply", "on_event", "close"):
            assert callable(getattr(cls, method)), (name, method)


def test_fapfile_consumer_satisfies_the_protocol(tmp_path):
    c = get_consumer("fapfile", path=tmp_path / "out.fap")
    assert isinstance(c, Consumer)


def test_unknown_consumer_names_the_known_ones():
    with pytest.raises(fapstream.FapStreamError, match="unknown consumer 'nope'; known: .*fapfile"):
        get_consumer("nope")
