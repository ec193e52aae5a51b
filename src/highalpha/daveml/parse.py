"""Read DAVE-ML 2.0 (AIAA S-119) files safely into :class:`~highalpha.daveml.model.DaveMLModel`.

Safety: the XML is parsed with ``defusedxml``, which refuses every entity declaration (so no
"billion laughs" expansion and no external entities) and never retrieves a DTD or anything else
over the network. A DOCTYPE line is allowed (every real DAVE-ML file has one) but its DTD is not
read, so named entities from the MathML DTD such as ``&pi;`` are rejected; character references
(``&#960;``) are fine. MathML nesting is capped (:data:`highalpha.daveml.mathml.MAX_DEPTH`).

Strictness: every element is checked against what DAVEfunc.dtd allows where it appears; an
unexpected element, a missing required element or attribute, a number that is not a number, a
table whose size does not match its breakpoints, a reference to something undefined or a cyclic
definition raises :class:`~highalpha.daveml.errors.DaveMLError` with a one-line message naming the
file and the element (with its varID/gtID/bpID/utID/name). Element order is not enforced.

Leniency (each case is recorded in ``model.notes``):

- an ``initialValue`` that is not a plain number but a constant arithmetic expression such as
  ``(2/5)&#960;`` (``orbital_sphere_inertia.dml``) is evaluated (numbers, + - * / ^ and
  parentheses, ``pi``/``&#960;``, implicit multiplication): 0.4*pi = 1.2566 there;
- ``units`` and ``name`` of a variableDef default to "" and the varID when missing;
- ``confidenceBound`` (a DTD placeholder) is read and ignored.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from os import PathLike
from pathlib import Path

import numpy as np
from defusedxml import DefusedXmlException
from defusedxml import ElementTree as SafeET

from highalpha.daveml.checkdata import Signal, StaticShot
from highalpha.daveml.constant_arithmetic import constant_expression
from highalpha.daveml.elements import ElementReader, element_children, local_name
from highalpha.daveml.errors import DaveMLError
from highalpha.daveml.functions import (
    BreakpointDef,
    DependentVar,
    Function,
    GriddedTableDef,
    IndependentVar,
    UngriddedTableDef,
)
from highalpha.daveml.mathml import parse_math
from highalpha.daveml.metadata import (
    Author,
    Bounds,
    ContactInfo,
    FileHeader,
    ModificationRecord,
    Provenance,
    Reference,
    Uncertainty,
)
from highalpha.daveml.model import DaveMLModel, VariableDef

__all__ = ["DAVEML_NS", "parse_daveml", "read_daveml"]

DAVEML_NS = "http://daveml.org/2010/DAVEML"
XLINK_HREF = "{http://www.w3.org/1999/xlink}href"


def read_daveml(path: str | PathLike[str]) -> DaveMLModel:
    """Read a DAVE-ML file.

    Parameters
    ----------
    path
        The ``.dml``/``.xml`` file.

    Returns
    -------
    DaveMLModel
        The checked, ready-to-evaluate model; ``model.notes`` lists quirks met while reading.

    Raises
    ------
    DaveMLError
        If the file cannot be read, is not well-formed, declares entities, or is not valid
        DAVE-ML that this reader can evaluate.
    """
    source = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise DaveMLError(f"cannot read file ({error.strerror or error})", source) from None
    return parse_daveml(data, source)


def parse_daveml(text: str | bytes, source: str = "<string>") -> DaveMLModel:
    """Parse DAVE-ML from a string or bytes; ``source`` names it in error messages."""
    try:
        root = SafeET.fromstring(text, forbid_dtd=False, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as error:
        raise _refusal(error, source) from None
    except ET.ParseError as error:
        raise DaveMLError(f"not well-formed XML ({error})", source) from None
    return _Reader(source).model(root)


def _refusal(error: DefusedXmlException, source: str) -> DaveMLError:
    name = getattr(error, "name", None)
    kind = type(error).__name__
    if kind == "EntitiesForbidden":
        return DaveMLError(
            "entity declarations are refused (entity expansion and external entities are disabled)",
            source,
            "!ENTITY",
            name,
        )
    if kind == "ExternalReferenceForbidden":
        return DaveMLError("external references are refused", source, "!ENTITY", name)
    return DaveMLError(f"refused by the safe XML parser ({kind}: {error})", source, "!DOCTYPE")


class _Reader(ElementReader):
    """One file's worth of parsing state (provenance ids, notes) and error context."""

    def __init__(self, source: str) -> None:
        super().__init__(source)
        self.provenances: dict[str, Provenance] = {}

    # -- document ----------------------------------------------------------------------------
    def model(self, root: ET.Element) -> DaveMLModel:
        if local_name(root.tag) != "DAVEfunc":
            raise self.fail(
                f"root element is <{local_name(root.tag)}>, expected <DAVEfunc>", "DAVEfunc"
            )
        namespace = root.tag[1:].split("}")[0] if root.tag.startswith("{") else ""
        if namespace not in ("", DAVEML_NS):
            self.note(f"DAVEfunc namespace {namespace!r} is not {DAVEML_NS!r}; read anyway")
        children = self.check_children(root, "DAVEfunc", None)
        header_element = self.single(children, "fileHeader", "DAVEfunc", None, required=True)
        header = self.file_header(header_element)
        variables, breakpoints, gridded, ungridded, raw_functions = [], [], [], [], []
        shots: list[StaticShot] = []
        check_provenance = None
        for child in children:
            tag = local_name(child.tag)
            if tag == "variableDef":
                variables.append(self.variable(child))
            elif tag == "breakpointDef":
                breakpoints.append(self.breakpoint(child))
            elif tag == "griddedTableDef":
                gridded.append(self.gridded_table(child, top_level=True))
            elif tag == "ungriddedTableDef":
                ungridded.append(self.ungridded_table(child, top_level=True))
            elif tag == "function":
                raw_functions.append(child)
        # Functions may refer to tables defined at the top level or inside other functions.
        inline_tables: dict[str, GriddedTableDef | UngriddedTableDef] = {}
        parsed = [self.function(element, inline_tables) for element in raw_functions]
        tables: dict[str, GriddedTableDef | UngriddedTableDef] = {}
        for table in gridded:
            tables[table.gt_id] = table  # type: ignore[index]
        for table in ungridded:
            tables[table.ut_id] = table  # type: ignore[index]
        for ident, table in inline_tables.items():
            if ident in tables:
                kind = (
                    "griddedTableDef" if isinstance(table, GriddedTableDef) else "ungriddedTableDef"
                )
                raise self.fail("defined more than once", kind, ident)
            tables[ident] = table
        functions = [build(tables) for build in parsed]
        check_data = self.single(children, "checkData", "DAVEfunc", None, required=False)
        if check_data is not None:
            check_provenance, shots = self.check_data(check_data)
        return DaveMLModel(
            variables,
            header=header,
            breakpoints=breakpoints,
            gridded_tables=gridded,
            ungridded_tables=ungridded,
            functions=functions,
            check_cases=shots,
            check_provenance=check_provenance,
            source=self.source,
            notes=self.notes,
        )

    # -- header and provenance ---------------------------------------------------------------
    def file_header(self, element: ET.Element) -> FileHeader:
        owner = "fileHeader"
        children = self.check_children(element, owner, None)
        creation = [
            c for c in children if local_name(c.tag) in ("creationDate", "fileCreationDate")
        ]
        if len(creation) > 1:
            raise self.fail("more than one creationDate", owner, None)
        return FileHeader(
            name=element.get("name"),
            authors=tuple(
                self.author(c, owner, None) for c in children if local_name(c.tag) == "author"
            ),
            creation_date=self.require(creation[0], "date", owner, None) if creation else None,
            version=self.text(self.single(children, "fileVersion", owner, None, False)),
            description=self.text(self.single(children, "description", owner, None, False)),
            references=tuple(
                self.reference(c) for c in children if local_name(c.tag) == "reference"
            ),
            modifications=tuple(
                self.modification(c) for c in children if local_name(c.tag) == "modificationRecord"
            ),
            provenances=tuple(
                self.provenance(c, owner, None)
                for c in children
                if local_name(c.tag) == "provenance"
            ),
        )

    def author(self, element: ET.Element, owner: str, ident: str | None) -> Author:
        children = self.check_children(element, owner, ident)
        return Author(
            name=self.require(element, "name", owner, ident),
            org=element.get("org", ""),
            email=element.get("email"),
            xns=element.get("xns"),
            addresses=tuple(self.text(c) or "" for c in children if local_name(c.tag) == "address"),
            contacts=tuple(
                ContactInfo(self.text(c) or "", c.get("contactInfoType"), c.get("contactLocation"))
                for c in children
                if local_name(c.tag) == "contactInfo"
            ),
        )

    def reference(self, element: ET.Element) -> Reference:
        ref_id = self.identifier(element, "refID")
        children = self.check_children(element, "reference", ref_id)
        return Reference(
            ref_id=ref_id,
            author=element.get("author", ""),
            title=element.get("title", ""),
            date=element.get("date", ""),
            accession=element.get("accession"),
            classification=element.get("classification"),
            href=element.get(XLINK_HREF) or element.get("href"),
            description=self.text(self.single(children, "description", "reference", ref_id, False)),
        )

    def modification(self, element: ET.Element) -> ModificationRecord:
        mod_id = self.identifier(element, "modID")
        owner = "modificationRecord"
        children = self.check_children(element, owner, mod_id)
        return ModificationRecord(
            mod_id=mod_id,
            date=element.get("date", ""),
            authors=tuple(
                self.author(c, owner, mod_id) for c in children if local_name(c.tag) == "author"
            ),
            description=self.text(self.single(children, "description", owner, mod_id, False)),
            ref_id=element.get("refID"),
            extra_ref_ids=tuple(
                self.require(c, "refID", owner, mod_id)
                for c in children
                if local_name(c.tag) == "extraDocRef"
            ),
        )

    def provenance(self, element: ET.Element, owner: str, ident: str | None) -> Provenance:
        children = self.check_children(element, owner, ident)
        creation = [
            c for c in children if local_name(c.tag) in ("creationDate", "functionCreationDate")
        ]
        provenance = Provenance(
            authors=tuple(
                self.author(c, owner, ident) for c in children if local_name(c.tag) == "author"
            ),
            creation_date=self.require(creation[0], "date", owner, ident) if creation else None,
            document_refs=tuple(
                self.require(c, "refID", owner, ident)
                for c in children
                if local_name(c.tag) == "documentRef"
            ),
            modification_refs=tuple(
                self.require(c, "modID", owner, ident)
                for c in children
                if local_name(c.tag) == "modificationRef"
            ),
            description=self.text(self.single(children, "description", owner, ident, False)),
            prov_id=element.get("provID"),
        )
        if provenance.prov_id:
            if provenance.prov_id in self.provenances:
                raise self.fail(
                    f"provID {provenance.prov_id!r} defined more than once", owner, ident
                )
            self.provenances[provenance.prov_id] = provenance
        return provenance

    def provenance_of(
        self, children: list[ET.Element], owner: str, ident: str | None
    ) -> Provenance | None:
        full = self.single(children, "provenance", owner, ident, False)
        ref = self.single(children, "provenanceRef", owner, ident, False)
        if full is not None and ref is not None:
            raise self.fail("both <provenance> and <provenanceRef>", owner, ident)
        if full is not None:
            return self.provenance(full, owner, ident)
        if ref is not None:
            prov_id = self.require(ref, "provID", owner, ident)
            if prov_id not in self.provenances:
                raise self.fail(f"provenanceRef to undefined provID {prov_id!r}", owner, ident)
            return self.provenances[prov_id]
        return None

    def uncertainty(
        self, children: list[ET.Element], owner: str, ident: str | None
    ) -> Uncertainty | None:
        element = self.single(children, "uncertainty", owner, ident, False)
        if element is None:
            return None
        effect = self.require(element, "effect", owner, ident)
        if effect not in ("additive", "multiplicative", "percentage", "absolute"):
            raise self.fail(f"uncertainty effect={effect!r} is not allowed", owner, ident)
        pdfs = self.check_children(element, owner, ident)
        if len(pdfs) != 1:
            raise self.fail(
                "<uncertainty> needs exactly one <normalPDF> or <uniformPDF>", owner, ident
            )
        pdf = pdfs[0]
        parts = self.check_children(pdf, owner, ident)
        bounds = tuple(self.bounds(c, owner, ident) for c in parts if local_name(c.tag) == "bounds")
        if local_name(pdf.tag) == "normalPDF":
            if len(bounds) != 1:
                raise self.fail("<normalPDF> needs exactly one <bounds>", owner, ident)
            return Uncertainty(
                effect,
                "normal",
                bounds,
                num_sigmas=self.number(pdf.get("numSigmas"), "numSigmas", owner, ident),
                correlates_with=tuple(
                    self.require(c, "varID", owner, ident)
                    for c in parts
                    if local_name(c.tag) == "correlatesWith"
                ),
                correlations=tuple(
                    (
                        self.require(c, "varID", owner, ident),
                        self.number(c.get("corrCoef"), "corrCoef", owner, ident),
                    )
                    for c in parts
                    if local_name(c.tag) == "correlation"
                ),
            )
        if not 1 <= len(bounds) <= 2:
            raise self.fail("<uniformPDF> needs one or two <bounds>", owner, ident)
        return Uncertainty(effect, "uniform", bounds)

    def bounds(self, element: ET.Element, owner: str, ident: str | None) -> Bounds:
        children = self.check_children(element, owner, ident)
        if not children:
            return Bounds(value=self.number(self.text(element), "<bounds>", owner, ident))
        if len(children) != 1:
            raise self.fail("<bounds> must hold one number, dataTable or variableRef", owner, ident)
        child = children[0]
        if local_name(child.tag) == "dataTable":
            return Bounds(table=self.numbers(child, owner, ident))
        return Bounds(variable=self.require(child, "varID", owner, ident))

    # -- variables ---------------------------------------------------------------------------
    def variable(self, element: ET.Element) -> VariableDef:
        owner = "variableDef"
        var_id = self.identifier(element, "varID")
        children = self.check_children(element, owner, var_id)
        flags = {local_name(c.tag) for c in children}
        for flag in (
            "isInput",
            "isControl",
            "isDisturbance",
            "isState",
            "isStateDeriv",
            "isOutput",
            "isStdAIAA",
        ):
            found = self.single(children, flag, owner, var_id, False)
            if found is not None and (element_children(found) or (found.text or "").strip()):
                raise self.fail(f"<{flag}/> must be empty", owner, var_id)
        calculation = None
        calc_element = self.single(children, "calculation", owner, var_id, False)
        if calc_element is not None:
            inner = element_children(calc_element)
            if len(inner) != 1 or local_name(inner[0].tag) != "math":
                raise self.fail("<calculation> must hold exactly one <math> element", owner, var_id)
            calculation = parse_math(inner[0], lambda message: self.fail(message, owner, var_id))
        units = element.get("units")
        if units is None:
            self.note(f"variable {var_id!r}: no units attribute (DTD requires one); taken as ''")
        name = element.get("name")
        if name is None:
            self.note(f"variable {var_id!r}: no name attribute (DTD requires one); varID used")
        text = element.get("initialValue")
        initial, initial_text = self.initial_value(text, var_id)
        return VariableDef(
            var_id=var_id,
            name=name if name is not None else var_id,
            units=units or "",
            calculation=calculation,
            initial_value=initial,
            initial_value_text=initial_text,
            min_value=self.optional_number(element.get("minValue"), "minValue", owner, var_id),
            max_value=self.optional_number(element.get("maxValue"), "maxValue", owner, var_id),
            description=self.text(self.single(children, "description", owner, var_id, False)),
            is_input="isInput" in flags,
            is_control="isControl" in flags,
            is_disturbance="isDisturbance" in flags,
            is_state="isState" in flags,
            is_state_deriv="isStateDeriv" in flags,
            is_output="isOutput" in flags,
            is_std_aiaa="isStdAIAA" in flags,
            axis_system=element.get("axisSystem"),
            sign=element.get("sign"),
            alias=element.get("alias"),
            symbol=element.get("symbol"),
            provenance=self.provenance_of(children, owner, var_id),
            uncertainty=self.uncertainty(children, owner, var_id),
        )

    def initial_value(self, text: str | None, var_id: str) -> tuple[float | None, str | None]:
        if text is None or not text.strip():
            return None, None
        try:
            return float(text), None
        except ValueError:
            pass
        value = constant_expression(text)
        if value is None:
            raise self.fail(f"initialValue {text!r} is not a number", "variableDef", var_id)
        self.note(
            f"variable {var_id!r}: initialValue {text!r} is not a number; "
            f"read as the arithmetic expression it spells, {value!r}"
        )
        return value, text

    # -- tables ------------------------------------------------------------------------------
    def breakpoint(self, element: ET.Element) -> BreakpointDef:
        owner = "breakpointDef"
        bp_id = self.identifier(element, "bpID")
        children = self.check_children(element, owner, bp_id)
        values_element = self.single(children, "bpVals", owner, bp_id, required=True)
        values = self.numbers(values_element, owner, bp_id)  # type: ignore[arg-type]
        if values.size == 0:
            raise self.fail("<bpVals> is empty", owner, bp_id)
        if not np.all(np.isfinite(values)):
            raise self.fail("breakpoints must be finite", owner, bp_id)
        steps = np.diff(values)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise self.fail(
                f"breakpoints must increase strictly (value {i + 1} = {values[i]:g}, "
                f"value {i + 2} = {values[i + 1]:g})",
                owner,
                bp_id,
            )
        return BreakpointDef(
            bp_id,
            values,
            name=element.get("name"),
            units=element.get("units", ""),
            description=self.text(self.single(children, "description", owner, bp_id, False)),
        )

    def gridded_table(
        self, element: ET.Element, top_level: bool, function: str = ""
    ) -> GriddedTableDef:
        owner = "griddedTableDef"
        gt_id = element.get("gtID")
        if top_level or local_name(element.tag) == "griddedTableDef":
            gt_id = self.identifier(element, "gtID", function or None)
        ident = gt_id or function
        children = self.check_children(element, owner, ident)
        refs = self.single(children, "breakpointRefs", owner, ident, required=True)
        bp_refs = self.check_children(refs, owner, ident)  # type: ignore[arg-type]
        if not bp_refs:
            raise self.fail("<breakpointRefs> is empty", owner, ident)
        data = self.single(children, "dataTable", owner, ident, required=True)
        if self.single(children, "confidenceBound", owner, ident, False) is not None:
            self.note(f"table {ident!r}: confidenceBound ignored")
        return GriddedTableDef(
            gt_id=gt_id,
            breakpoint_ids=tuple(self.require(r, "bpID", owner, ident) for r in bp_refs),
            data=self.numbers(data, owner, ident),  # type: ignore[arg-type]
            name=element.get("name"),
            units=element.get("units", ""),
            description=self.text(self.single(children, "description", owner, ident, False)),
            provenance=self.provenance_of(children, owner, ident),
            uncertainty=self.uncertainty(children, owner, ident),
        )

    def ungridded_table(
        self, element: ET.Element, top_level: bool, function: str = ""
    ) -> UngriddedTableDef:
        owner = "ungriddedTableDef"
        ut_id = element.get("utID")
        if top_level or local_name(element.tag) == "ungriddedTableDef":
            ut_id = self.identifier(element, "utID", function or None)
        ident = ut_id or function
        children = self.check_children(element, owner, ident)
        rows = [c for c in children if local_name(c.tag) == "dataPoint"]
        if not rows:
            raise self.fail("no <dataPoint>", owner, ident)
        values = [self.numbers(row, owner, ident) for row in rows]
        width = values[0].size
        for i, row in enumerate(values):
            if row.size != width:
                raise self.fail(
                    f"dataPoint {i + 1} has {row.size} numbers, dataPoint 1 has {width}",
                    owner,
                    ident,
                )
        if self.single(children, "confidenceBound", owner, ident, False) is not None:
            self.note(f"table {ident!r}: confidenceBound ignored")
        return UngriddedTableDef(
            ut_id=ut_id,
            points=np.vstack(values),
            name=element.get("name"),
            units=element.get("units", ""),
            description=self.text(self.single(children, "description", owner, ident, False)),
            provenance=self.provenance_of(children, owner, ident),
            uncertainty=self.uncertainty(children, owner, ident),
            mod_ids=tuple(row.get("modID") for row in rows),
        )

    # -- functions ---------------------------------------------------------------------------
    def function(
        self, element: ET.Element, inline_tables: dict[str, GriddedTableDef | UngriddedTableDef]
    ) -> Callable[[dict[str, GriddedTableDef | UngriddedTableDef]], Function]:
        """Parse a function; returns a builder that resolves its table reference later."""
        owner = "function"
        name = self.require(element, "name", owner, None)
        children = self.check_children(element, owner, name)
        tags = [local_name(c.tag) for c in children]
        description = self.text(self.single(children, "description", owner, name, False))
        provenance = self.provenance_of(children, owner, name)
        simple = "independentVarPts" in tags or "dependentVarPts" in tags
        full = any(t in tags for t in ("independentVarRef", "dependentVarRef", "functionDefn"))
        if simple and full:
            raise self.fail(
                "mixes independentVarPts/dependentVarPts with independentVarRef/functionDefn",
                owner,
                name,
            )
        if simple:
            independents = tuple(
                self.independent(c, name, points=True)
                for c in children
                if local_name(c.tag) == "independentVarPts"
            )
            dep = self.single(children, "dependentVarPts", owner, name, required=True)
            dependent = DependentVar(
                var_id=self.require(dep, "varID", owner, name),  # type: ignore[arg-type]
                points=self.numbers(dep, owner, name),  # type: ignore[arg-type]
                name=dep.get("name"),  # type: ignore[union-attr]
                units=dep.get("units"),  # type: ignore[union-attr]
                sign=dep.get("sign"),  # type: ignore[union-attr]
            )
            if not independents:
                raise self.fail("missing required <independentVarPts>", owner, name)
            built = Function(
                name, independents, dependent, None, False, None, description, provenance
            )
            return lambda tables: built
        independents = tuple(
            self.independent(c, name, points=False)
            for c in children
            if local_name(c.tag) == "independentVarRef"
        )
        if not independents:
            raise self.fail("missing required <independentVarRef>", owner, name)
        dep = self.single(children, "dependentVarRef", owner, name, required=True)
        dependent = DependentVar(self.require(dep, "varID", owner, name))  # type: ignore[arg-type]
        defn = self.single(children, "functionDefn", owner, name, required=True)
        inner = self.check_children(defn, owner, name)  # type: ignore[arg-type]
        if len(inner) != 1:
            raise self.fail(
                f"<functionDefn> needs exactly one table or table reference, found {len(inner)}",
                owner,
                name,
            )
        table_element = inner[0]
        kind = local_name(table_element.tag)
        defn_name = defn.get("name")  # type: ignore[union-attr]
        if kind in ("griddedTableRef", "ungriddedTableRef"):
            attribute = "gtID" if kind == "griddedTableRef" else "utID"
            ref_id = self.require(table_element, attribute, owner, name)
            wanted = GriddedTableDef if kind == "griddedTableRef" else UngriddedTableDef
            table_kind = "griddedTableDef" if kind == "griddedTableRef" else "ungriddedTableDef"

            def resolve(tables: dict[str, GriddedTableDef | UngriddedTableDef]) -> Function:
                table = tables.get(ref_id)
                if not isinstance(table, wanted):
                    raise self.fail(f"<{kind}> to undefined {table_kind} {ref_id!r}", owner, name)
                return Function(
                    name, independents, dependent, table, False, defn_name, description, provenance
                )

            return resolve
        if kind in ("griddedTableDef", "griddedTable"):
            table: GriddedTableDef | UngriddedTableDef = self.gridded_table(
                table_element, top_level=False, function=name
            )
            table_id = table.gt_id
        else:
            table = self.ungridded_table(table_element, top_level=False, function=name)
            table_id = table.ut_id
        if table_id:
            if table_id in inline_tables:
                raise self.fail("defined more than once", table_kind_of(table), table_id)
            inline_tables[table_id] = table
        built = Function(
            name, independents, dependent, table, True, defn_name, description, provenance
        )
        return lambda tables: built

    def independent(self, element: ET.Element, function: str, points: bool) -> IndependentVar:
        owner = "function"
        var_id = self.require(element, "varID", owner, function)
        return IndependentVar(
            var_id=var_id,
            min=self.optional_number(element.get("min"), f"{var_id} min", owner, function),
            max=self.optional_number(element.get("max"), f"{var_id} max", owner, function),
            extrapolate=element.get("extrapolate", "neither").strip(),
            interpolate=element.get("interpolate", "linear").strip(),
            points=self.numbers(element, owner, function) if points else None,
            name=element.get("name"),
            units=element.get("units"),
            sign=element.get("sign"),
        )

    # -- check data --------------------------------------------------------------------------
    def check_data(self, element: ET.Element) -> tuple[Provenance | None, list[StaticShot]]:
        children = self.check_children(element, "checkData", None)
        provenance = self.provenance_of(children, "checkData", None)
        shots = [self.static_shot(c) for c in children if local_name(c.tag) == "staticShot"]
        if not shots:
            raise self.fail("no <staticShot>", "checkData")
        return provenance, shots

    def static_shot(self, element: ET.Element) -> StaticShot:
        owner = "staticShot"
        name = self.require(element, "name", owner, None)
        children = self.check_children(element, owner, name)

        def signals(tag: str, required: bool) -> tuple[Signal, ...]:
            group = self.single(children, tag, owner, name, required)
            if group is None:
                return ()
            items = self.check_children(group, owner, name)
            return tuple(self.signal(item, name, tag) for item in items)

        return StaticShot(
            name=name,
            inputs=signals("checkInputs", required=False),
            internals=signals("internalValues", required=False),
            outputs=signals("checkOutputs", required=True),
            description=self.text(self.single(children, "description", owner, name, False)),
            ref_id=element.get("refID"),
            provenance=self.provenance_of(children, owner, name),
        )

    def signal(self, element: ET.Element, shot: str, group: str) -> Signal:
        owner = "staticShot"
        parts = self.check_children(element, owner, shot)

        def part(tag: str) -> str | None:
            return self.text(self.single(parts, tag, owner, shot, False))

        name, var_id, legacy = part("signalName"), part("varID"), part("signalID")
        if var_id is not None and legacy is not None:
            raise self.fail(f"{group} signal has both <varID> and <signalID>", owner, shot)
        identifier = var_id if var_id is not None else legacy
        if name is None and identifier is None:
            raise self.fail(f"{group} signal has neither <signalName> nor <varID>", owner, shot)
        label = name or identifier
        value = self.single(parts, "signalValue", owner, shot, required=True)
        tol = part("tol")
        return Signal(
            value=self.number(self.text(value), f"signalValue of {label!r}", owner, shot),
            name=name,
            units=part("signalUnits"),
            var_id=identifier,
            tol=None if tol is None else self.number(tol, f"tol of {label!r}", owner, shot),
            legacy_id=legacy is not None,
        )


def table_kind_of(table: GriddedTableDef | UngriddedTableDef) -> str:
    """The DAVE-ML element name of a table definition."""
    return "griddedTableDef" if isinstance(table, GriddedTableDef) else "ungriddedTableDef"
