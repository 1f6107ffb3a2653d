"""The values printed in the thesis, typed once (thesis/printed.py); importing nothing of the
package.
"""
