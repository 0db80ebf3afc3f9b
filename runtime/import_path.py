"""``package.module:ClassName`` references from a project, checked before importing.

Blocks (``type:``) and drivers (``driver:``) may name a class of the user's own
package. The text is checked to be a dotted module path of identifiers and a class
identifier first, so a relative (``.foo:X``), empty (``:X``) or otherwise malformed
path gets a plain message instead of whatever ``importlib`` raises for it; an
exception raised while the module imports is reported the same way.
"""

from __future__ import annotations

import importlib
import re

_IDENTIFIER = r"[A-Za-z_][A-Za-z0-9_]*"
_MODULE = re.compile(rf"^{_IDENTIFIER}(\.{_IDENTIFIER})*$")
_CLASS = re.compile(rf"^{_IDENTIFIER}$")
FORM = "'package.module:ClassName'"


def split_import_path(text: str) -> tuple[str, str]:
    """``"pkg.mod:Cls"`` -> ``("pkg.mod", "Cls")``.

    Raises
    ------
    ValueError
        When the text is not a dotted module path of identifiers, one ``:`` and a
        class identifier.
    """
    module_name, sep, class_name = text.partition(":")
    if not sep:
        raise ValueError(f"expected {FORM}, found {text!r}")
    if not _MODULE.match(module_name):
        raise ValueError(f"expected {FORM} with an absolute, dotted module path, found the "
                         f"module {module_name!r}")
    if not _CLASS.match(class_name):
        raise ValueError(f"expected {FORM} with a class name after ':', found "
                         f"{class_name!r}")
    return module_name, class_name


def import_attribute(text: str) -> object:
    """The object a ``package.module:ClassName`` text names.

    Raises
    ------
    ValueError
        For a malformed path, a module that cannot be imported (or raises while it
        imports) and a module without that name.
    """
    module_name, class_name = split_import_path(text)
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ValueError(f"cannot import module {module_name!r}: {err}") from None
    except Exception as err:  # the user's module failed while importing
        raise ValueError(f"module {module_name!r} failed while importing: "
                         f"{type(err).__name__}: {err}") from None
    try:
        return getattr(module, class_name)
    except AttributeError:
        raise ValueError(f"module {module_name!r} has no class {class_name!r}") from None
