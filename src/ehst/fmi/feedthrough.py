"""Direct-feedthrough outputs of an ehst FMU slave, computed when they are read.

A slave's feedthrough outputs (those that depend on its inputs at the same time) are computed
by :meth:`~ehst.fmi.slave.EhstSlave.compute_outputs`, or, where they fall into independent
groups, by one method per group (:attr:`FeedthroughGroups.feedthrough_groups`): a read then
computes only the group of the outputs read, and a write makes stale only the groups fed by
the inputs written. One flag per group says whether its outputs are those of the current
inputs.
"""

from __future__ import annotations


class FeedthroughGroups:
    """The feedthrough bookkeeping of :class:`~ehst.fmi.slave.EhstSlave` (a mixin: it uses
    the slave's ``_outputs``, ``_ensure_configured`` and ``_refuse``)."""

    #: Method name -> the feedthrough outputs it computes from the inputs they depend on, for
    #: a slave whose feedthrough outputs fall into independent groups: reading an output then
    #: computes only its group, and writing an input makes stale only the groups that depend
    #: on it. None: one group, :meth:`compute_outputs`, for every feedthrough output.
    feedthrough_groups: dict[str, tuple[str, ...]] | None = None

    def _init_feedthrough(self) -> None:
        # one flag per feedthrough group: its outputs are not those of the current inputs
        self._stale: list[bool] = [True]
        self._all_stale = (True,)
        self._group_methods: list = []  # per group: the bound method computing it
        self._groups_fed: dict[str, tuple[int, ...]] = {}  # input name -> groups it feeds
        self._group_of: dict[str, int] = {}  # feedthrough output name -> its group

    def _resolve_groups(self) -> None:
        """Number the feedthrough groups and map inputs and outputs to them (once)."""
        if self._group_methods:
            return
        through = [port for port in self._outputs if port.depends_on]
        declared = self.feedthrough_groups or {"compute_outputs": tuple(p.name for p in through)}
        for group, (method, names) in enumerate(declared.items()):
            self._group_methods.append(getattr(self, method))
            for name in names:
                self._group_of[name] = group
        missing = [port.name for port in through if port.name not in self._group_of]
        if missing:
            raise ValueError(f"feedthrough outputs {missing} are in no feedthrough group")
        fed: dict[str, set] = {}
        for port in through:
            for dep in port.depends_on:
                fed.setdefault(dep, set()).add(self._group_of[port.name])
        self._groups_fed = {name: tuple(sorted(groups)) for name, groups in fed.items()}
        self._stale = [True] * len(self._group_methods)
        self._all_stale = tuple(self._stale)

    def _feeding(self, input_names) -> tuple[int, ...]:
        """The groups fed by any of ``input_names`` (one name or several)."""
        self._resolve_groups()
        names = (input_names,) if isinstance(input_names, str) else input_names
        return tuple(sorted({g for name in names for g in self._groups_fed.get(name, ())}))

    def _groups_computing(self, output_names) -> tuple[int, ...]:
        """The groups that compute any of the feedthrough ``output_names``."""
        self._resolve_groups()
        return tuple(sorted({self._group_of[name] for name in output_names
                             if name in self._group_of}))

    def mark_stale(self, groups=None) -> None:
        """Mark feedthrough groups (all when None) as to be computed again before a read."""
        stale = self._stale
        if groups is None:
            stale[:] = self._all_stale
            return
        for group in groups:
            stale[group] = True

    def outputs_stale(self) -> bool:
        """True if any feedthrough group is to be computed again."""
        return any(self._stale)

    def _refresh_feedthrough(self, groups=None) -> None:
        """Compute the stale ones of ``groups`` (all when None) from the current inputs."""
        if not self._ensure_configured():
            return
        stale, methods = self._stale, self._group_methods
        for group in range(len(stale)) if groups is None else groups:
            if not stale[group]:
                continue
            try:
                methods[group]()
            except Exception as error:  # must not reach pythonfmu
                self._refuse(f"computing outputs failed: {error}")
                return
            stale[group] = False
