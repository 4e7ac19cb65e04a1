"""Call-log assertions for engine tests."""


def assert_ran(log, did=(), did_not=()):
    """``did`` ops appear in the call log, ``did_not`` ops do not."""
    names = [e if isinstance(e, str) else e[0] for e in log]
    for d in did:
        assert d in names, f"{d} did not run; log: {names}"
    for d in did_not:
        assert d not in names, f"{d} ran but should not have; log: {names}"
