"""The paper's Sec. VI reproduction (``dipc reproduce``)."""
