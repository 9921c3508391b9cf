"""Units at a connection: two ends that both declare a unit must agree; an end that declares
none (pythonfmu writes no units) connects to any unit, with one warning per component.
"""

from __future__ import annotations

from .interface import Port

__all__ = ["note_unitless", "unit_message", "unitless_notes", "units_clash"]


def units_clash(out: Port, inp: Port) -> bool:
    """True where an element's two ends both declare a unit and the units differ (an end
    that declares none connects to any unit)."""
    return any(a and b and a != b for a, b in zip(out.units, inp.units, strict=True))


def note_unitless(conn, out: Port, inp: Port, unitless: dict) -> None:
    """Record the ends of ``conn`` without a unit whose other end declares one."""
    for ref, port, other in ((conn.source, out, inp), (conn.target, inp, out)):
        if any(not a and b for a, b in zip(port.units, other.units, strict=True)):
            unitless.setdefault(ref.component, []).append(port.name)


def unitless_notes(components, unitless: dict) -> tuple[str, ...]:
    """One warning per component with connected ports that declare no unit."""
    notes = []
    for component in components:
        ports = unitless.get(component.name)
        if ports:
            fmu = f"{component.interface.model_name} ('{component.interface.path.name}')"
            notes.append(f"{component.name}: {fmu} declares no unit on {len(ports)} connected "
                         f"port(s) ({', '.join(ports)}): taken as the connected ends' units")
    return tuple(notes)


def unit_message(conn, out: Port, inp: Port) -> str:
    """The problem of a connection whose ends declare different units."""
    for k, (a, b) in enumerate(zip(out.units, inp.units, strict=True)):
        if a and b and a != b:
            element = f" element {k + 1}" if out.vector else ""
            return (f"unit mismatch{element}: '{conn.source}' is in {a or '(no unit)'!s}, "
                    f"'{conn.target}' expects {b or '(no unit)'!s}: expected equal units "
                    "(or check_units = false)")
    return "unit mismatch"
