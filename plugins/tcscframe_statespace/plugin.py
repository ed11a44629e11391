from tcscframe import hookimpl


@hookimpl
def tcsc_register_uncertainty_sets():
    return []
