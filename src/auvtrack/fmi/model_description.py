"""The FMI 2.0 co-simulation ``modelDescription.xml`` of an FMU, rendered from its variable table.

What it declares (FMI 2.0.4 specification, chapters 2.2 and 4.3): the co-simulation capabilities (fixed
communication step: no variable step, no interpolation of inputs, no FMU state get/set), the unit definitions the
variables use, the default experiment (step size = the sample time), every variable with its causality,
variability, unit, start value and value reference, and the ``ModelStructure``: every output, with no
dependencies on inputs at a communication point (outputs change only in ``fmi2DoStep``; the masters in
:mod:`auvtrack.fmi.cosim` rely on that to order the two units). No ``InitialUnknowns``: every output has
``initial="exact"`` (its start value is its value at the start time).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from datetime import UTC, datetime

import jinja2

from auvtrack.fmi.variables import UNITS, Variable

__all__ = ["TEMPLATE", "model_description", "xml_double"]

TEMPLATE = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{{ model_name | e }}"
  guid="{{ guid }}"
  description="{{ description | e }}"
  generationTool="{{ tool | e }}"
  generationDateAndTime="{{ date }}"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="{{ model_identifier }}"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="false"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false">
    <SourceFiles>
{%- for f in sources %}
      <File name="{{ f }}"/>
{%- endfor %}
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
{%- for name, (base, factor) in units %}
    <Unit name="{{ name | e }}">
      <BaseUnit{% for k, v in base.items() %} {{ k }}="{{ v }}"{% endfor %}
        {%- if factor != 1.0 %} factor="{{ factor }}"{% endif %}/>
    </Unit>
{%- endfor %}
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: a refused call (bad communication step, state out of bounds)"/>
    <Category name="logStatusWarning" description="Warnings"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="{{ stop_time }}" stepSize="{{ step_size }}"/>
  <ModelVariables>
{%- for v in variables %}
    <!-- index {{ loop.index }} -->
    <ScalarVariable name="{{ v.name | e }}" valueReference="{{ v.vr }}" causality="{{ v.causality }}"
      variability="{{ v.variability }}"{% if v.initial %} initial="{{ v.initial }}"{% endif %}
      description="{{ v.description | e }}">
      <Real{% if v.unit %} unit="{{ v.unit | e }}"{% endif %} start="{{ xml_double(v.start) }}"/>
    </ScalarVariable>
{%- endfor %}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{%- for i in outputs %}
      <Unknown index="{{ i }}" dependencies=""/>
{%- endfor %}
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def xml_double(x: float) -> str:
    """``x`` as an ``xs:double`` that reads back to the same double (``INF``, ``-INF``, ``NaN``, or repr).

    Parameters
    ----------
    x : float

    Returns
    -------
    str
    """
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "INF" if x > 0 else "-INF"
    return repr(x)


def model_description(
    *,
    model_name: str,
    model_identifier: str,
    guid: str,
    description: str,
    variables: Sequence[Variable],
    step_size: float,
    stop_time: float,
    sources: Sequence[str],
    tool: str,
) -> str:
    """The modelDescription.xml text of a co-simulation FMU.

    Parameters
    ----------
    model_name, model_identifier : str
        FMI model name and identifier (the shared library's name, a C identifier).
    guid : str
        The FMU's GUID (``{...}``), also compiled into the glue, which refuses another.
    description : str
        One line on what the unit is.
    variables : sequence of Variable
        Numbered (:func:`auvtrack.fmi.variables.numbered`).
    step_size : float
        Communication step of the default experiment [s] (the sample time).
    stop_time : float
        Stop time of the default experiment [s] (the scenario's duration).
    sources : sequence of str
        The C files in ``sources/`` a tool compiles to rebuild the binary.
    tool : str
        Generation tool and version.

    Returns
    -------
    str
        XML text.
    """
    env = jinja2.Environment(undefined=jinja2.StrictUndefined, autoescape=False, keep_trailing_newline=True)
    used = sorted({v.unit for v in variables if v.unit})
    unknown = [u for u in used if u not in UNITS]
    if unknown:
        raise ValueError(f"undeclared FMI units {unknown}")
    outputs = [i + 1 for i, v in enumerate(variables) if v.causality == "output"]  # ModelVariables' 1-based index
    return env.from_string(TEMPLATE).render(
        model_name=model_name, model_identifier=model_identifier, guid=guid, description=description,
        tool=tool, date=datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"), sources=list(sources),
        units=[(u, UNITS[u]) for u in used], stop_time=xml_double(stop_time), step_size=xml_double(step_size),
        variables=list(variables), outputs=outputs, xml_double=xml_double,
    )  # fmt: skip
