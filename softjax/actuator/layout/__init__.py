"""Automatic actuator layouts: :mod:`.grammar` (the segment orders a finger or thumb may have, their
exact lower bounds) and :mod:`.search` (each candidate designed, ranked; behind ``softjax design
--layouts``). The layouts.json document is :mod:`softjax.reports.layout`."""
