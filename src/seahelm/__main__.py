from seahelm.cli import main

if __name__ == "__main__":  # not in a campaign's worker processes, which import this module
    main()
